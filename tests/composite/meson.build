test_composite = executable('test_composite',
  files('main.cpp', 'test_invariance.cpp', 'test_schedules.cpp'),
  cpp_args : boost_test_args,
  dependencies : [composite_dep, render_dep, boost_test_dep])
test('composite', test_composite, suite : 'composite', timeout : 300, env : test_env)
