# tvvr-bench: one file per benchmark family, one CLI11 subcommand each; built at the top of build/.
bench_sources = files('main.cpp', 'bench_common.cpp', 'bench_runtime.cpp', 'bench_io.cpp', 'bench_render.cpp',
  'bench_soak.cpp', 'sweep_table.cpp', 'plots.cpp', 'bench_sweep.cpp', 'bench_paper.cpp',
  'bench_regroup.cpp', 'bench_codec.cpp')
# zstd only here: the lossless candidate tvvr-bench codecs measures against blosc (docs/formats.md).
bench_deps = [pipeline_dep, cli11_dep, dependency('libzstd')]
