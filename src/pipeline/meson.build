pipeline_lib = static_library('tvvr_pipeline',
  files('plan.cpp', 'plan_memory.cpp', 'manifest.cpp', 'range.cpp', 'range_cache.cpp', 'range_scan.cpp', 'animator.cpp', 'auto_partition.cpp', 'auto_run.cpp', 'frame_output.cpp', 'host.cpp', 'node.cpp', 'on_demand.cpp', 'timeline.cpp', 'blend.cpp'),
  include_directories : inc,
  dependencies : [runtime_dep, io_dep, volume_dep, render_dep, composite_dep, output_dep, metrics_dep, model_dep, hwy_dep])
pipeline_dep = declare_dependency(link_with : pipeline_lib, include_directories : inc,
  dependencies : [runtime_dep, io_dep, volume_dep, render_dep, composite_dep, output_dep, metrics_dep, model_dep])
