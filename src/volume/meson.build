volume_lib = static_library('tvvr_volume',
  files('decompose.cpp', 'nrrd.cpp', 'raw.cpp', 'series.cpp', 'bricked.cpp', 'synth.cpp'),
  include_directories : inc,
  dependencies : [common_dep, zlib_dep, json_dep])
volume_dep = declare_dependency(link_with : volume_lib, include_directories : inc,
  dependencies : [common_dep, zlib_dep, json_dep])
