test_metrics = executable('test_metrics',
  files('main.cpp', 'test_metrics.cpp', 'test_csv.cpp'),
  cpp_args : boost_test_args,
  dependencies : [metrics_dep, boost_test_dep])
test('metrics', test_metrics, suite : 'metrics', timeout : 60, env : test_env)
