# Frame writers: not built yet (issue 4).
output_dep = declare_dependency(include_directories : inc, dependencies : [common_dep, exr_dep, png_dep])
