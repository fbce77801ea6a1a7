runtime_lib = static_library('tvvr_runtime',
  files('asio_impl.cpp', 'machine.cpp', 'pinning.cpp'),
  include_directories : inc,
  dependencies : [common_dep, asio_dep, threads_dep])
runtime_dep = declare_dependency(link_with : runtime_lib, include_directories : inc,
  dependencies : [common_dep, asio_dep, threads_dep])
