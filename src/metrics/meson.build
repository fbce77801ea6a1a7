# Metrics: not built yet (issue 5).
metrics_dep = declare_dependency(include_directories : inc, dependencies : [common_dep])
