# libFuzzer targets (clang only; -Dfuzz=true): each compiles the sources it exercises itself, with
# coverage and ASan/UBSan, so the rest of the build stays uninstrumented. ./run.sh fuzz runs them.
if cpp.get_id() != 'clang'
  error('-Dfuzz=true needs clang (libFuzzer)')
endif
fuzz_flags = ['-fsanitize=fuzzer,address,undefined', '-fno-sanitize-recover=all', '-fno-omit-frame-pointer']
# The NRRD, BOV and legacy VTK parsers are built alone (TVVR_PARSER_ONLY leaves out the readers
# that need the rest of volume/).
fuzz_nrrd = executable('fuzz_nrrd',
  files('fuzz_nrrd.cpp', '../src/volume/nrrd.cpp', '../src/volume/header_lines.cpp'),
  include_directories : inc,
  cpp_args : fuzz_flags + ['-DTVVR_PARSER_ONLY'],
  link_args : fuzz_flags,
  dependencies : [common_dep, zlib_dep])
fuzz_tf = executable('fuzz_tf',
  files('fuzz_tf.cpp', '../src/render/transfer_function.cpp', '../src/render/colour_space.cpp'), builtin_presets,
  include_directories : inc,
  cpp_args : fuzz_flags,
  link_args : fuzz_flags,
  dependencies : [common_dep, json_dep])
fuzz_bov = executable('fuzz_bov',
  files('fuzz_bov.cpp', '../src/volume/bov.cpp', '../src/volume/header_lines.cpp'),
  include_directories : inc,
  cpp_args : fuzz_flags + ['-DTVVR_PARSER_ONLY'],
  link_args : fuzz_flags,
  dependencies : [common_dep])
fuzz_legacy_vtk = executable('fuzz_legacy_vtk',
  files('fuzz_legacy_vtk.cpp', '../src/volume/legacy_vtk.cpp', '../src/volume/ascii.cpp',
        '../src/volume/header_lines.cpp'),
  include_directories : inc,
  cpp_args : fuzz_flags + ['-DTVVR_PARSER_ONLY'],
  link_args : fuzz_flags,
  dependencies : [common_dep])
fuzz_vtk_blocks = executable('fuzz_vtk_blocks',
  files('fuzz_vtk_blocks.cpp', '../src/volume/vtk_blocks.cpp'),
  include_directories : inc,
  cpp_args : fuzz_flags,
  link_args : fuzz_flags,
  dependencies : [common_dep, zlib_dep])
# The .vti reader with what it calls: the data blocks, ASCII values, the header rules, the
# readers' shared helpers and pugixml (a system library: not instrumented).
fuzz_vti = executable('fuzz_vti',
  files('fuzz_vti.cpp', '../src/volume/vti.cpp', '../src/volume/vtk_blocks.cpp', '../src/volume/ascii.cpp',
        '../src/volume/header_lines.cpp', '../src/volume/reader.cpp'),
  include_directories : inc,
  cpp_args : fuzz_flags,
  link_args : fuzz_flags,
  dependencies : [common_dep, zlib_dep, pugixml_dep])
# The live view's request rules alone; Asio header-only here (its compiled part is runtime's).
fuzz_serve_rules = executable('fuzz_serve_rules',
  files('fuzz_serve_rules.cpp', '../src/serve/rules.cpp'),
  include_directories : inc,
  cpp_args : fuzz_flags + ['-UASIO_SEPARATE_COMPILATION', '-DASIO_STANDALONE'],
  link_args : fuzz_flags,
  dependencies : [common_dep, asio_dep, threads_dep])
