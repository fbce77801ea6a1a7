# The live view: websocketpp (Debian's libwebsocketpp-dev, header-only) on the project's standalone
# Asio, the page compiled in. websocketpp 0.8.2 uses Asio's deprecated names (io_service, strand,
# expires_from_now), which is why the project no longer defines ASIO_NO_DEPRECATED (meson.build).
websocketpp_dep = dependency('websocketpp', required : false)
if not websocketpp_dep.found()
  if not cpp.has_header('websocketpp/version.hpp')
    error('the live view needs websocketpp: apt-get install libwebsocketpp-dev (run.sh does)')
  endif
  websocketpp_dep = declare_dependency()
endif
serve_page = files('page/index.html', 'page/app.js', 'page/style.css', 'page/explore.html', 'page/explore.js')
serve_assets = custom_target('serve_assets',
  input : serve_page,
  output : 'assets.cpp',
  command : [find_program('python3'), files('embed.py'), '@OUTPUT@', '@INPUT@'])
serve_ws_lib = static_library('tvvr_serve_ws',
  files('server.cpp', 'explore_routes.cpp'),
  include_directories : inc,
  cpp_args : ['-DASIO_STANDALONE'],
  dependencies : [common_dep, runtime_dep, metrics_dep, output_dep, websocketpp_dep, asio_dep, threads_dep])
serve_lib = static_library('tvvr_serve',
  files('rules.cpp', 'explore.cpp', 'frame_dir.cpp', 'frame_store.cpp', 'finished_run.cpp'), serve_assets,
  include_directories : inc,
  link_with : serve_ws_lib,
  dependencies : [common_dep, runtime_dep, metrics_dep, output_dep, json_dep])
serve_dep = declare_dependency(link_with : [serve_lib, serve_ws_lib], include_directories : inc,
  dependencies : [common_dep, runtime_dep, metrics_dep, output_dep])
