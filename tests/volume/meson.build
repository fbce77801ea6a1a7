test_volume = executable('test_volume',
  files('main.cpp', 'test_nrrd.cpp', 'test_nrrd_limits.cpp', 'test_header_lines.cpp', 'test_gzip.cpp', 'test_series.cpp', 'test_bricked.cpp', 'test_synth.cpp', 'test_formats.cpp', 'test_codec.cpp'),
  cpp_args : boost_test_args,
  dependencies : [volume_dep, boost_test_dep, test_support_dep])
test('volume', test_volume, suite : 'volume', timeout : 120, env : test_env)
