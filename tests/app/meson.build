# The app suite runs the real build/tvvr and build/tvvr-bench (TVVR_BUILD_DIR) as child
# processes, so it depends on them.
test_app = executable('test_app',
  files('main.cpp', 'test_bad_readers.cpp', 'test_bad_options.cpp', 'test_bad_output.cpp', 'test_hardening.cpp', 'test_memory.cpp', 'test_memory_budget.cpp', 'test_formats_render.cpp', 'test_output_dir.cpp',
        'test_signals.cpp', 'test_conventions.cpp', 'test_libraries.cpp', 'test_look.cpp', 'test_geometry.cpp',
        'test_compressed_store.cpp'),
  # The sonames: for the cases where those libraries do not load (test_libraries.cpp; FFmpeg's
  # from its headers, as movie.cpp makes them).
  cpp_args : boost_test_args + format_sonames,
  # libnetcdf and libhdf5 write the files whose sizes overflow (a few KB that claim 2^63 voxels).
  dependencies : [boost_test_dep, test_support_dep, netcdf_dep, output_dep] + hdf5_dep + av_headers)  # output: the frames' pixels and headers (test_look.cpp, test_geometry.cpp)
# Preloaded into tvvr by the allocation-failure cases (test_memory.cpp): libfail_malloc.so here.
fail_malloc = shared_module('fail_malloc', files('../support/fail_malloc.cpp'))
# The annotation font on its own, for the sweep of allocation failures inside FreeType.
font_probe = executable('font_probe', files('font_probe.cpp'), dependencies : [output_dep])
test('app', test_app, suite : 'app', timeout : 300, env : test_env, depends : [tvvr, tvvr_bench, fail_malloc, font_probe])
