# Format readers use each format's own library where Debian has one (docs/formats.md says why).
# Debian's serial HDF5 through its pkg-config file (meson's own 'hdf5' lookup crashes on it),
# plus the high-level library for H5LTopen_file_image.
hdf5_hl = cpp.find_library('hdf5_serial_hl', required : false)
if not hdf5_hl.found()
  hdf5_hl = cpp.find_library('hdf5_hl')
endif
hdf5_dep = [dependency('hdf5-serial', required : false), hdf5_hl]
if not hdf5_dep[0].found()
  hdf5_dep = [dependency('hdf5', method : 'pkg-config'), hdf5_hl]
endif
# meson looks NetCDF up through the C compiler (its pkg-config file is for C).
add_languages('c', native : false, required : true)
netcdf_dep = dependency('netcdf', language : 'c')
pugixml_dep = dependency('pugixml')
volume_lib = static_library('tvvr_volume',
  files('decompose.cpp', 'nrrd.cpp', 'raw.cpp', 'series.cpp', 'bricked.cpp', 'synth.cpp',
        'reader.cpp', 'decode.cpp', 'ascii.cpp', 'vtk_blocks.cpp', 'vti.cpp', 'collection.cpp',
        'legacy_vtk.cpp', 'bov.cpp', 'hdf5.cpp', 'netcdf.cpp', 'header_lines.cpp'),
  include_directories : inc,
  dependencies : [common_dep, zlib_dep, json_dep, netcdf_dep, pugixml_dep] + hdf5_dep)
volume_dep = declare_dependency(link_with : volume_lib, include_directories : inc,
  dependencies : [common_dep, zlib_dep, json_dep, netcdf_dep, pugixml_dep] + hdf5_dep)
