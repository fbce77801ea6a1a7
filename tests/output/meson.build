test_output = executable('test_output',
  files('main.cpp', '../support/failing_new.cpp', 'test_frames.cpp', 'test_layout.cpp', 'test_annotate.cpp', 'test_movie.cpp'),
  cpp_args : boost_test_args,
  dependencies : [output_dep, render_dep, boost_test_dep, test_support_dep, av_deps])  # render: cameras and maps to annotate with; FFmpeg: to decode the movies
test('output', test_output, suite : 'output', timeout : 120, env : test_env)
