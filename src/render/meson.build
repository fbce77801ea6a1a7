# Ray caster: camera, transfer functions, the init stage (gradients) and the brick ray caster.
render_lib = static_library('tvvr_render',
  files('camera.cpp', 'transfer_function.cpp', 'init.cpp', 'raycast.cpp', 'raycast_simd.cpp', 'init_simd.cpp'),
  include_directories : inc,
  dependencies : [volume_dep, json_dep, hwy_dep])
render_dep = declare_dependency(link_with : render_lib, include_directories : inc,
  dependencies : [volume_dep, json_dep, hwy_dep])
