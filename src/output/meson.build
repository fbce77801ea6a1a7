# Frame writers and readers (OpenEXR half RGBA with attributes, PNG), annotations (FreeType text,
# legend, outline, axes) and the movie encoder (FFmpeg's libraries, loaded by movie.cpp with
# dlopen when a movie is opened: only their headers here, so a run without --movie does not map
# FFmpeg and its codecs' 130 libraries at start-up).
av_headers = []
foreach d : av_deps
  av_headers += d.partial_dependency(compile_args : true, includes : true)
endforeach
output_lib = static_library('tvvr_output',
  files('exr.cpp', 'png.cpp', 'layout.cpp', 'text.cpp', 'annotate.cpp', 'movie.cpp', 'settings.cpp'),
  include_directories : inc,
  dependencies : [common_dep, exr_dep, png_dep, zlib_dep, freetype_dep, av_headers, dl_dep])
output_dep = declare_dependency(link_with : output_lib, include_directories : inc,
  dependencies : [common_dep, exr_dep, png_dep, zlib_dep, freetype_dep, av_headers, dl_dep])
