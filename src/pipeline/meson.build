# Pipelined animator: not built yet (issue 5).
pipeline_dep = declare_dependency(include_directories : inc,
  dependencies : [runtime_dep, io_dep, volume_dep, render_dep, composite_dep, output_dep, metrics_dep, model_dep])
