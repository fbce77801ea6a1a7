# Frame writers and readers: OpenEXR half RGBA with attributes, PNG for quick looks.
output_lib = static_library('tvvr_output',
  files('exr.cpp', 'png.cpp'),
  include_directories : inc,
  dependencies : [common_dep, exr_dep, png_dep])
output_dep = declare_dependency(link_with : output_lib, include_directories : inc,
  dependencies : [common_dep, exr_dep, png_dep])
