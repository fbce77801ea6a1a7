test_output = executable('test_output',
  files('main.cpp', 'test_frames.cpp', 'test_layout.cpp', 'test_annotate.cpp', 'test_movie.cpp'),
  cpp_args : boost_test_args,
  dependencies : [output_dep, render_dep, boost_test_dep, test_support_dep])  # render: cameras and maps to annotate with
test('output', test_output, suite : 'output', timeout : 120, env : test_env)
