# Performance model: equations 4.1-4.3, calibration, simulator, choice of L. Pure code.
model_lib = static_library('tvvr_model',
  files('equations.cpp', 'calibration.cpp', 'calibration_cache.cpp', 'simulate.cpp', 'choose.cpp'),
  include_directories : inc,
  dependencies : [common_dep, metrics_dep])
model_dep = declare_dependency(link_with : model_lib, include_directories : inc,
  dependencies : [common_dep, metrics_dep])
