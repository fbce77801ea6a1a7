# tvvr: a pipelined renderer for time-varying volume data (Chiueh and Ma), one process, no MPI.
project('tvvr', 'cpp',
  version : '0.1.0',
  meson_version : '>=1.0.0',
  default_options : [
    'cpp_std=c++20',
    'warning_level=3',
    'werror=true',
    'buildtype=debugoptimized',
    'b_ndebug=false',
  ])

cpp = meson.get_compiler('cpp')

# GCC 12 (Debian 12's) destroys a temporary in a co_await expression twice when it is passed
# by value to a coroutine, e.g. `co_await box.send(message{...})`: a double free of every
# payload. GCC 13 fixed it; until then tvvr is built with clang (run.sh sets CXX=clang++).
if cpp.get_id() == 'gcc' and cpp.version().version_compare('<13')
  error('GCC ' + cpp.version() + ' miscompiles coroutines (temporaries in co_await expressions are destroyed twice); configure with CXX=clang++, as ./run.sh does')
endif
if cpp.get_id() == 'clang'
  # Asio 1.22 detects C++20 coroutines on clang only through <experimental/coroutine>, which
  # libstdc++ does not have; clang >= 14 with libstdc++ has <coroutine>.
  add_project_arguments('-DASIO_HAS_CO_AWAIT', '-DASIO_HAS_STD_COROUTINE', language : 'cpp')
  # UBSan's 'function' check makes clang 14 fail on coroutines ("Cannot represent a difference
  # across sections", llvm/llvm-project#49689); every other UBSan check stays on.
  if get_option('b_sanitize').contains('undefined')
    add_project_arguments('-fno-sanitize=function', language : 'cpp')
  endif
endif

# Asio is compiled once (asio_impl.cpp); every other translation unit sees only the declarations.
# Not ASIO_NO_DEPRECATED: websocketpp (src/serve/) needs Asio's deprecated names, and under
# separate compilation that macro must be the same in every translation unit: it changes the
# return type of the compiled asio_handler_allocate and the virtual functions of
# io_context::service, so a mix crashes (docs/live-view.md). New code still uses only the
# current names (io_context, post, expires_after).
add_project_arguments('-DASIO_SEPARATE_COMPILATION', language : 'cpp')
if get_option('native')
  add_project_arguments('-march=native', language : 'cpp')
endif

threads_dep = dependency('threads')

# System package first, wrap file in subprojects/ second.
if cpp.has_header('asio.hpp')
  asio_dep = declare_dependency()
else
  asio_dep = dependency('asio', fallback : ['asio', 'asio_dep'])
endif
uring_dep = dependency('liburing', version : '>=2.0', fallback : ['liburing', 'uring_dep'])
cli11_dep = dependency('CLI11', fallback : ['cli11', 'CLI11_dep'])
exr_dep = dependency('OpenEXR', version : '>=3.0', include_type : 'system')
zlib_dep = dependency('zlib')
png_dep = dependency('libpng', include_type : 'system')
# Annotations (FreeType) and the movie encoder (FFmpeg's libraries).
freetype_dep = dependency('freetype2', include_type : 'system')
av_deps = [dependency('libavformat', include_type : 'system'), dependency('libavcodec', include_type : 'system'),
           dependency('libswscale', include_type : 'system'), dependency('libavutil', include_type : 'system')]
# Google Highway: the ray caster's SIMD kernels, compiled for every x86/ARM target and
# dispatched at run time (no -march=native needed for full speed).
hwy_dep = dependency('libhwy')
dl_dep = dependency('dl')
json_dep = dependency('nlohmann_json', fallback : ['nlohmann_json', 'nlohmann_json_dep'])
boost_test_dep = dependency('boost', modules : ['unit_test_framework'], required : get_option('tests'), include_type : 'system')

inc = include_directories('src')

subdir('src')
subdir('bench')

tvvr = executable('tvvr', 'src/main.cpp',
  dependencies : [app_dep],
  install : true)

tvvr_bench = executable('tvvr-bench', bench_sources,
  dependencies : [bench_deps],
  install : true)

if get_option('tests')
  subdir('tests')
endif
if get_option('fuzz')
  subdir('fuzz')
endif
