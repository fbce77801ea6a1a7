# Compositing: visibility order, one file per strategy, the over operator, the in-memory executor.
composite_lib = static_library('tvvr_composite',
  files('visibility.cpp', 'schedule.cpp', 'binary_swap.cpp', 'direct_send.cpp', 'in_memory.cpp'),
  include_directories : inc,
  dependencies : [common_dep, volume_dep])
composite_dep = declare_dependency(link_with : composite_lib, include_directories : inc,
  dependencies : [common_dep, volume_dep])
