test_runtime = executable('test_runtime',
  files('main.cpp', '../support/failing_new.cpp', 'test_pinning.cpp', 'test_mailbox.cpp', 'test_machine.cpp', 'test_stress.cpp', 'test_local.cpp'),
  cpp_args : boost_test_args,
  dependencies : [runtime_dep, boost_test_dep, test_support_dep])
test('runtime', test_runtime, suite : 'runtime', timeout : 120, env : test_env)
