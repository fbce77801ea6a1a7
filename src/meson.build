# One static library per module; dependencies point one way:
# app -> pipeline -> {render, composite, io, volume, metrics, output, model} -> runtime -> common;
# render, composite and output sit side by side over common (the image, the camera parameters).
subdir('common')
subdir('runtime')
subdir('volume')
subdir('io')
subdir('render')
subdir('composite')
subdir('output')
subdir('metrics')
subdir('model')
subdir('serve')
subdir('pipeline')
subdir('app')
