# Compositing: not built yet (issue 4).
composite_dep = declare_dependency(include_directories : inc, dependencies : [volume_dep])
