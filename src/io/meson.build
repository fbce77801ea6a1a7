# The I/O manager: one backend per file (io_uring, pread thread), chosen at run time after probing.
io_lib = static_library('tvvr_io',
  files('io_manager.cpp', 'uring_backend.cpp', 'pread_backend.cpp', 'read_ahead.cpp', 'settings.cpp'),
  include_directories : inc,
  dependencies : [runtime_dep, uring_dep])
io_dep = declare_dependency(link_with : io_lib, include_directories : inc,
  dependencies : [runtime_dep, uring_dep])
