# The app suite runs the real build/tvvr (TVVR_BUILD_DIR) as a child process, so it depends on it.
test_app = executable('test_app',
  files('main.cpp', 'test_bad_inputs.cpp', 'test_formats_render.cpp'),
  cpp_args : boost_test_args,
  dependencies : [boost_test_dep])
test('app', test_app, suite : 'app', timeout : 300, env : test_env, depends : [tvvr])
