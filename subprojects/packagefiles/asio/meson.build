# Standalone Asio is headers only; tvvr compiles its implementation once itself.
project('asio', 'cpp', version : '1.24.0')
asio_dep = declare_dependency(include_directories : include_directories('asio/include'),
  compile_args : ['-DASIO_STANDALONE'])
