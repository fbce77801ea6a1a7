# I/O manager: not built yet (issue 3).
io_dep = declare_dependency(include_directories : inc, dependencies : [volume_dep, runtime_dep, uring_dep])
