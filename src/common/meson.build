# version.hpp carries project()'s version to the binaries and the output manifest.
configure_file(input : 'version.hpp.in', output : 'version.hpp',
  configuration : {'version' : meson.project_version()})
common_dep = declare_dependency(include_directories : inc)
