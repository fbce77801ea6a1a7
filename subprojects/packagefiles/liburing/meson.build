# liburing built without its configure script: the two headers configure would generate are
# written here for a Linux >= 5.6 userspace (linux/time_types.h and linux/openat2.h exist).
project('liburing', 'c', version : '2.5', default_options : ['c_std=gnu11'])
conf = configuration_data()
configure_file(output : 'compat.h', configuration : conf, input : 'compat.h.in')
configure_file(output : 'io_uring_version.h', configuration : conf, input : 'io_uring_version.h.in')
gen_inc = include_directories('.')
uring = static_library('uring',
  files('src/setup.c', 'src/queue.c', 'src/register.c', 'src/syscall.c', 'src/version.c'),
  include_directories : [include_directories('src/include'), gen_inc],
  c_args : ['-D_GNU_SOURCE', '-DLIBURING_INTERNAL', '-include', 'compat.h'])
uring_dep = declare_dependency(link_with : uring, include_directories : [include_directories('src/include'), gen_inc])
meson.override_dependency('liburing', uring_dep)
