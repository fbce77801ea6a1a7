# Ray caster: not built yet (issue 4).
render_dep = declare_dependency(include_directories : inc, dependencies : [volume_dep, json_dep])
