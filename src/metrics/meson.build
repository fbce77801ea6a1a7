# Metrics: the run's event log, derived figures, and their CSV files. Pure code, no threads.
metrics_lib = static_library('tvvr_metrics',
  files('metrics.cpp', 'csv.cpp'),
  include_directories : inc,
  dependencies : [common_dep])
metrics_dep = declare_dependency(link_with : metrics_lib, include_directories : inc,
  dependencies : [common_dep])
