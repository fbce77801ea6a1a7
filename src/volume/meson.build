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
# Compressed bricked stores (volume/codec.cpp): zfp (Debian ships no pkg-config file for it) and
# blosc.
zfp_dep = cpp.find_library('zfp', has_headers : ['zfp.h'])
blosc_dep = dependency('blosc')
# The two libraries are loaded with dlopen on the first file of theirs (common/shared_library.hpp):
# only their headers here, so that a run binds neither, nor the 34 libraries they bring, at
# start-up. Their sonames from the linker's cache, as ctypes finds them (ldconfig -p).
hdf5_name = hdf5_dep[0].name() == 'hdf5-serial' ? 'hdf5_serial' : 'hdf5'
format_sonames = []
python3 = find_program('python3')
foreach lib : [['NETCDF', 'netcdf'], ['HDF5', hdf5_name], ['HDF5_HL', hdf5_name + '_hl']]
  soname = run_command(python3, '-c',
    'import ctypes.util, sys; print(ctypes.util.find_library(sys.argv[1]) or "")', lib[1], check : true).stdout().strip()
  if soname == ''
    error('cannot find the soname of lib' + lib[1] + ' (ctypes.util.find_library looks in ldconfig\'s cache)')
  endif
  format_sonames += '-DTVVR_' + lib[0] + '_SONAME="' + soname + '"'
endforeach
format_headers = [netcdf_dep.partial_dependency(compile_args : true, includes : true),
                  hdf5_dep[0].partial_dependency(compile_args : true, includes : true)]
volume_lib = static_library('tvvr_volume',
  files('decompose.cpp', 'nrrd.cpp', 'raw.cpp', 'series.cpp', 'bricked.cpp', 'synth.cpp',
        'codec.cpp', 'reader.cpp', 'format_table.cpp', 'decode.cpp', 'ascii.cpp', 'vtk_blocks.cpp', 'vti.cpp', 'collection.cpp',
        'legacy_vtk.cpp', 'bov.cpp', 'hdf5.cpp', 'netcdf.cpp', 'header_lines.cpp'),
  include_directories : inc,
  cpp_args : format_sonames,
  dependencies : [common_dep, zlib_dep, json_dep, pugixml_dep, dl_dep, zfp_dep, blosc_dep] + format_headers)
volume_dep = declare_dependency(link_with : volume_lib, include_directories : inc,
  dependencies : [common_dep, zlib_dep, json_dep, pugixml_dep, dl_dep, zfp_dep, blosc_dep] + format_headers)
