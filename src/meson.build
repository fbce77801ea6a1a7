# One static library per module; dependencies point one way:
# app -> pipeline -> {render, composite, io, volume, metrics, output, model} -> runtime.
subdir('common')
subdir('runtime')
subdir('volume')
subdir('io')
subdir('render')
subdir('composite')
subdir('output')
subdir('metrics')
subdir('model')
subdir('pipeline')
subdir('app')
