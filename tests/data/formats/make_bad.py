#!/usr/bin/python3
"""Writes the format cases of tests/data/bad/ (fmt_*) from the good fixtures beside this script:
truncated, corrupted and contradictory files of every new reader. Development time only; the
app suite (tests/app/test_bad_readers.cpp) reads the committed files."""
import os
import shutil

HERE = os.path.dirname(os.path.abspath(__file__))
BAD = os.path.join(HERE, "..", "bad")


def src(rel):
    return open(os.path.join(HERE, rel), "rb").read()


def put(name, data):
    with open(os.path.join(BAD, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


vti = src("vti/appended-raw_zlib_u32_le.vti")
u = vti.index(b"_", vti.index(b"<AppendedData")) + 1
put("fmt_vti_truncated.vti", vti[: u + 40])
# A zlib block whose bytes are corrupt: flip bytes inside the first compressed block.
hdr = 4 * 4  # UInt32: nblocks, block size, last size, first compressed size ... (>= 4 ints)
nb = int.from_bytes(vti[u:u + 4], "little")
data_start = u + 4 * (3 + nb)
corrupt = bytearray(vti)
for i in range(data_start + 2, data_start + 30):
    corrupt[i] ^= 0x5A
put("fmt_vti_bad_zlib.vti", bytes(corrupt))
# A header that says the block inflates to more than the array holds.
big = bytearray(vti)
big[u + 4:u + 8] = (int.from_bytes(vti[u + 4:u + 8], "little") * 2).to_bytes(4, "little")
put("fmt_vti_block_size_lies.vti", bytes(big))
put("fmt_vti_not_xml.vti", src("vti/ascii.vti").replace(b"</PointData>", b"</PointDta>"))
# (ascii.vti names a compressor already: it is replaced, not given twice, which is not XML.)
put("fmt_vti_lz4.vti", src("vti/ascii.vti").replace(b'compressor="vtkZLibDataCompressor"', b'compressor="vtkLZ4DataCompressor"'))
put("fmt_vti_int64.vti", src("vti/ascii.vti").replace(b'type="Float32"', b'type="Int64"'))
put("fmt_vti_polydata.vti", src("vti/ascii.vti").replace(b'type="ImageData"', b'type="PolyData"'))
put("fmt_vti_ascii_short.vti", src("vti/ascii.vti").replace(b"0.25 0.375", b"0.25", 1))
put("fmt_vti_ascii_word.vti", src("vti/ascii.vti").replace(b"0.25 0.375", b"0.25 zero", 1))
# One value more than the extent: refused as legacy ASCII refuses it (it was read, the extra dropped).
put("fmt_vti_ascii_long.vti", src("vti/ascii.vti").replace(b"0.25 0.375", b"0.25 0.375 0.5", 1))
# A collection naming a file that is not there, and one with two files at one time.
put("fmt_missing.pvd", '<?xml version="1.0"?>\n<VTKFile type="Collection"><Collection>\n'
    '<DataSet timestep="0" file="fmt_nowhere.vti"/>\n</Collection></VTKFile>\n')
shutil.copy(os.path.join(HERE, "vti/ascii.vti"), os.path.join(BAD, "fmt_step.vti"))
put("fmt_same_time.pvd", '<?xml version="1.0"?>\n<VTKFile type="Collection"><Collection>\n'
    '<DataSet timestep="1" file="fmt_step.vti"/>\n<DataSet timestep="1" file="fmt_step.vti"/>\n'
    '</Collection></VTKFile>\n')
put("fmt_series_no_time.vti.series", '{"file-series-version": "1.0", "files": [{"name": "fmt_step.vti"}]}')
# Sizes that disagree across files of one series.
os.makedirs(os.path.join(BAD, "fmt_mixed"), exist_ok=True)
shutil.copy(os.path.join(HERE, "vti/ascii.vti"), os.path.join(BAD, "fmt_mixed/a_0.vti"))
# (a_1 holds the values of its own extent, 12x10x7: more would be refused before the sizes compare.)
def first_values(vti, n):
    start = vti.index(b">", vti.index(b'format="ascii"')) + 1
    end = vti.index(b"</DataArray>", start)
    return vti[:start] + b"\n" + b" ".join(vti[start:end].split()[:n]) + b"\n" + vti[end:]


put("fmt_mixed/a_1.vti", first_values(src("vti/ascii.vti"), 12 * 10 * 7)
    .replace(b'WholeExtent="0 11 0 9 0 7"', b'WholeExtent="0 11 0 9 0 6"')
    .replace(b'Extent="0 11 0 9 0 7"', b'Extent="0 11 0 9 0 6"'))
# Legacy VTK: truncated binary, another data set, a point count that contradicts the sizes.
leg = src("legacy/bin_0.vtk")
put("fmt_legacy_truncated.vtk", leg[:-200])
put("fmt_legacy_unstructured.vtk", leg.replace(b"STRUCTURED_POINTS", b"UNSTRUCTURED_GRID"))
put("fmt_legacy_points.vtk", leg.replace(b"POINT_DATA 960", b"POINT_DATA 961"))
put("fmt_legacy_magic.vtk", b"# not a vtk file\n" + leg)
# BOV: a data file shorter than the header says, no DATA_FILE, an unknown format.
bov = src("bov/rho_0.bov").decode()
shutil.copy(os.path.join(HERE, "bov/rho_0.dat"), os.path.join(BAD, "fmt_rho.dat"))
put("fmt_bov_short.bov", bov.replace("rho_0.dat", "fmt_rho.dat").replace("DATA_SIZE: 12 10 8", "DATA_SIZE: 12 10 9"))
put("fmt_bov_no_file.bov", "\n".join(l for l in bov.splitlines() if not l.startswith("DATA_FILE")))
put("fmt_bov_format.bov", bov.replace("rho_0.dat", "fmt_rho.dat").replace("FLOAT", "COMPLEX_FLOAT"))
put("fmt_bov_size_word.bov", bov.replace("rho_0.dat", "fmt_rho.dat").replace("DATA_SIZE: 12 10 8", "DATA_SIZE: 12 ten 8"))
# NetCDF and HDF5: truncated files and files that are not what their names say.
put("fmt_truncated.nc", src("netcdf/classic_4d.nc")[:300])
put("fmt_text.nc", "this is not netcdf\n")
put("fmt_truncated.h5", src("hdf5/chunked_4d.h5")[:1500])
put("fmt_text.h5", "this is not hdf5\n")
shutil.copy(os.path.join(HERE, "netcdf/classic_4d.nc"), os.path.join(BAD, "fmt_two_vars.nc"))
shutil.copy(os.path.join(HERE, "hdf5/per_file/dump_0000.h5"), os.path.join(BAD, "fmt_two_sets.h5"))
# A 4-D NRRD whose last axis is not marked as time.
shutil.copy(os.path.join(HERE, "nrrd4d/no_kinds.nrrd"), os.path.join(BAD, "fmt_4d_no_kinds.nrrd"))
# The shared header rules (src/volume/header_lines.hpp, issue 15) for BOV and legacy VTK: a key
# given twice, a byte-order mark, sizes and offsets that overflow, a data file name with a space.
# (A header over the 1 MiB limit, a UTF-16 mark and control characters in names are made by the
# app test at run time.)
good_bov = bov.replace("rho_0.dat", "fmt_rho.dat")
put("fmt_bov_twice.bov", good_bov + "DATA_SIZE: 12 10 9\n")
put("fmt_bov_bom.bov", "\ufeff" + good_bov)
put("fmt_bov_size_overflow.bov", good_bov.replace("DATA_SIZE: 12 10 8", "DATA_SIZE: 2147483648 2147483648 2147483648"))
put("fmt_bov_size_huge.bov", good_bov.replace("DATA_SIZE: 12 10 8", "DATA_SIZE: 12 99999999999999999999 8"))
put("fmt_bov_offset_huge.bov", good_bov + "BYTE_OFFSET: 18446744073709551615\n")
put("fmt_bov_offset_negative.bov", good_bov + "BYTE_OFFSET: -1\n")
put("fmt_bov_offset_past_end.bov", good_bov + "BYTE_OFFSET: 9223372036854775807\n")
put("fmt_bov_space.bov", bov.replace("rho_0.dat", "no such data.dat"))
put("fmt_legacy_twice.vtk", leg.replace(b"ORIGIN 1 -2 3.5\n", b"ORIGIN 1 -2 3.5\nDIMENSIONS 12 10 8\n"))
put("fmt_legacy_spacing_twice.vtk", leg.replace(b"ORIGIN 1 -2 3.5\n", b"ORIGIN 1 -2 3.5\nASPECT_RATIO 1 1 1\n"))
lhead = leg.index(b"SCALARS rho float")
put("fmt_legacy_array_twice.vtk", leg + leg[lhead:])
put("fmt_legacy_bom.vtk", b"\xef\xbb\xbf" + leg)
put("fmt_legacy_dims_overflow.vtk", leg.replace(b"DIMENSIONS 12 10 8", b"DIMENSIONS 2147483648 2147483648 2147483648"))
put("fmt_legacy_points_huge.vtk", leg.replace(b"POINT_DATA 960", b"POINT_DATA 99999999999999999999"))
put("fmt_legacy_origin_infinite.vtk", leg.replace(b"ORIGIN 1 -2 3.5", b"ORIGIN 1 inf 3.5"))
# VTK XML and collections (issue 15): an attribute given twice (pugixml keeps the first), integer
# attributes that pugixml read leniently (an appended offset "abc" was 0: another array's block),
# extents past 2^63 or whose product overflows, non-finite spacing and times.
asc = src("vti/ascii.vti")
multi = src("vti/multi.vti")
put("fmt_vti_attribute_twice.vti", asc.replace(b'<DataArray type="Float32" Name="rho"', b'<DataArray type="Float32" Name="zzz" Name="rho"'))
put("fmt_vti_offset_word.vti", multi.replace(b'offset="6780"', b'offset="abc"'))
put("fmt_vti_offset_negative.vti", multi.replace(b'offset="6780"', b'offset="-1"'))
put("fmt_vti_offset_trailing.vti", multi.replace(b'offset="6780"', b'offset="6780abc"'))
put("fmt_vti_offset_huge.vti", multi.replace(b'offset="6780"', b'offset="18446744073709551615"'))
put("fmt_vti_offset_past_end.vti", multi.replace(b'offset="6780"', b'offset="9223372036854775807"'))
put("fmt_vti_extent_huge.vti", asc.replace(b'WholeExtent="0 11 0 9 0 7"', b'WholeExtent="0 1e300 0 9 0 7"'))
put("fmt_vti_extent_overflow.vti", asc.replace(b'Extent="0 11 0 9 0 7"', b'Extent="0 2147483647 0 2147483647 0 3"'))
put("fmt_vti_components_word.vti", asc.replace(b'Name="rho"', b'Name="rho" NumberOfComponents="1x"'))
put("fmt_vti_spacing_infinite.vti", asc.replace(b'Spacing="0.5 1 2"', b'Spacing="0.5 inf 2"'))
put("fmt_pvd_attribute_twice.pvd", '<?xml version="1.0"?>\n<VTKFile type="Collection"><Collection>\n'
    '<DataSet timestep="0" timestep="1" file="fmt_step.vti"/>\n</Collection></VTKFile>\n')
put("fmt_pvd_time_nan.pvd", '<?xml version="1.0"?>\n<VTKFile type="Collection"><Collection>\n'
    '<DataSet timestep="nan" file="fmt_step.vti"/>\n</Collection></VTKFile>\n')
