# Performance model: not built yet (issue 6).
model_dep = declare_dependency(include_directories : inc, dependencies : [common_dep, metrics_dep])
