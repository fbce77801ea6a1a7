# libFuzzer targets (clang only; -Dfuzz=true): each compiles the sources it exercises itself, with
# coverage and ASan/UBSan, so the rest of the build stays uninstrumented. ./run.sh fuzz runs them.
if cpp.get_id() != 'clang'
  error('-Dfuzz=true needs clang (libFuzzer)')
endif
fuzz_flags = ['-fsanitize=fuzzer,address,undefined', '-fno-sanitize-recover=all', '-fno-omit-frame-pointer']
fuzz_nrrd = executable('fuzz_nrrd',
  files('fuzz_nrrd.cpp', '../src/volume/nrrd.cpp'),
  include_directories : inc,
  cpp_args : fuzz_flags,
  link_args : fuzz_flags,
  dependencies : [common_dep, zlib_dep])
fuzz_tf = executable('fuzz_tf',
  files('fuzz_tf.cpp', '../src/render/transfer_function.cpp'),
  include_directories : inc,
  cpp_args : fuzz_flags,
  link_args : fuzz_flags,
  dependencies : [common_dep, json_dep])
