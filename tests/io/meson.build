test_io = executable('test_io',
  files('main.cpp', '../support/failing_new.cpp', 'test_io_manager.cpp', 'test_token_bucket.cpp', 'test_read_ahead.cpp', 'test_bricked_read.cpp'),
  cpp_args : boost_test_args,
  dependencies : [io_dep, volume_dep, boost_test_dep, test_support_dep])
test('io', test_io, suite : 'io', timeout : 180, env : test_env)
