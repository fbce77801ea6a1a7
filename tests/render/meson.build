test_render = executable('test_render',
  files('main.cpp', 'test_raycast.cpp', 'test_init.cpp', 'test_transfer_function.cpp', 'test_paraview_semantics.cpp', 'test_camera_path.cpp', 'test_reference.cpp', 'test_simd.cpp', 'test_preintegration.cpp'),
  cpp_args : boost_test_args,
  dependencies : [render_dep, hwy_dep, boost_test_dep])
test('render', test_render, suite : 'render', timeout : 120, env : test_env)
