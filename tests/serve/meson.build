test_serve = executable('test_serve',
  files('main.cpp', 'test_rules.cpp', 'test_server.cpp'),
  cpp_args : boost_test_args,
  dependencies : [serve_dep, json_dep, boost_test_dep, test_support_dep])
test('serve', test_serve, suite : 'serve', timeout : 120, env : test_env)
