# Frame writers and readers (OpenEXR half RGBA with attributes, PNG), annotations (FreeType text,
# legend, outline, axes) and the movie encoder (FFmpeg's libraries).
output_lib = static_library('tvvr_output',
  files('exr.cpp', 'png.cpp', 'layout.cpp', 'text.cpp', 'annotate.cpp', 'movie.cpp'),
  include_directories : inc,
  dependencies : [common_dep, exr_dep, png_dep, zlib_dep, freetype_dep, av_deps])
output_dep = declare_dependency(link_with : output_lib, include_directories : inc,
  dependencies : [common_dep, exr_dep, png_dep, zlib_dep, freetype_dep, av_deps])
