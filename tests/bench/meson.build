# The harness's pure code: medians per configuration, the sweep CSV round trip.
test_bench = executable('test_bench',
  files('main.cpp', 'test_sweep_table.cpp', '../../bench/sweep_table.cpp', '../../bench/bench_common.cpp'),
  cpp_args : boost_test_args,
  include_directories : include_directories('../../bench'),
  dependencies : [metrics_dep, common_dep, cli11_dep, boost_test_dep])
test('bench', test_bench, suite : 'bench', timeout : 60, env : test_env)
