# Ray caster: camera, transfer functions, the init stage (gradients) and the brick ray caster.
python3 = find_program('python3')
# The built-in colour maps: JSON files (tvvr's own, and ParaView's under its names) compiled in.
builtin_presets = custom_target('builtin_presets',
  input : files('presets/tvvr.json', 'presets/paraview.json'),
  output : 'builtin_presets.cpp',
  command : [python3, files('presets/embed.py'), '@OUTPUT@', 'builtin_preset_files', '@INPUT@'])
render_lib = static_library('tvvr_render',
  files('camera.cpp', 'camera_path.cpp', 'view_settings.cpp', 'colour_space.cpp', 'transfer_function.cpp', 'preintegration.cpp', 'init.cpp', 'raycast.cpp', 'raycast_simd.cpp', 'init_simd.cpp'), builtin_presets,
  include_directories : inc,
  dependencies : [volume_dep, json_dep, hwy_dep])
render_dep = declare_dependency(link_with : render_lib, include_directories : inc,
  dependencies : [volume_dep, json_dep, hwy_dep])
