test_model = executable('test_model',
  files('main.cpp', 'test_equations.cpp', 'test_calibration.cpp', 'test_simulate.cpp',
        'test_choose.cpp', 'test_calibration_cache.cpp'),
  cpp_args : boost_test_args,
  dependencies : [model_dep, boost_test_dep, test_support_dep])
test('model', test_model, suite : 'model', timeout : 60, env : test_env)
