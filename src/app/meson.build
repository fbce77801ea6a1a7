# One file per subcommand; cli.cpp wires them into one CLI11 application.
app_lib = static_library('tvvr_app',
  files('cli.cpp', 'cmd_demo.cpp', 'cmd_synth.cpp', 'cmd_info.cpp', 'cmd_render.cpp',
        'cmd_convert.cpp', 'cmd_model.cpp', 'render_options.cpp', 'run_report.cpp', 'signals.cpp', 'input_options.cpp', 'contact_sheet.cpp',
        'live_view.cpp', 'cmd_view.cpp', 'cmd_explore.cpp'),
  include_directories : inc,
  dependencies : [pipeline_dep, serve_dep, cli11_dep])
app_dep = declare_dependency(link_with : app_lib, include_directories : inc,
  dependencies : [pipeline_dep, serve_dep, cli11_dep])
