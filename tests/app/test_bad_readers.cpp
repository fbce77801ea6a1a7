// The bad volume inputs through the real tvvr binary: every malformed file of tests/data/bad/
// (NRRD, raw, VTK XML and legacy, BOV, NetCDF, HDF5, collections), unreadable and missing inputs,
// series whose steps disagree, headers past their limits, sizes that overflow. One line each
// (bad_inputs.hpp says what else each case must hold).
#include <boost/test/unit_test.hpp>

#include <fcntl.h>
#include <hdf5.h>
#include <netcdf.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "bad_inputs.hpp"

using namespace tvvr::test::bad_inputs;

namespace {

std::vector<bad_case> corpus_cases() {
    // Files of tests/data/bad/, rendered as they are.
    struct file_case {
        std::string file;
        std::vector<std::string> expect;
    };
    const std::vector<file_case> files = {
        {"not_nrrd.nrrd", {"not a NRRD file", "'P5'"}},
        {"missing_dimension.nrrd", {"field 'dimension': missing"}},
        {"missing_sizes.nrrd", {"field 'sizes': missing"}},
        {"missing_type.nrrd", {"field 'type': missing"}},
        {"missing_encoding.nrrd", {"field 'encoding': missing"}},
        {"missing_endian.nrrd", {"field 'endian': missing (required for float data)"}},
        {"dimension_contradicts_sizes.nrrd", {"field 'sizes': expected 3 values, got 4"}},
        {"dimension_4.nrrd", {"dimension_4.nrrd: field 'kinds': a 4-D volume needs 'time' as the kind of its last axis"}},
        {"sizes_two.nrrd", {"field 'sizes': expected 3 values, got 2"}},
        {"size_zero.nrrd", {"field 'sizes': every size must be at least 1, got 0"}},
        {"size_negative.nrrd", {"field 'sizes': every size must be at least 1, got -5"}},
        {"size_not_a_number.nrrd", {"field 'sizes': expected an integer, got 'eight'"}},
        {"sizes_overflow.nrrd", {"field 'sizes': the voxel count overflows 64 bits"}},
        {"sizes_absurd.nrrd", {"field 'sizes': asks for 1000000000000000 bytes per step, more than the limit"}},
        {"type_unsupported.nrrd", {"field 'type': unsupported type 'complex'"}},
        {"encoding_unsupported.nrrd", {"field 'encoding': unsupported encoding 'bzip2'"}},
        {"endian_invalid.nrrd", {"field 'endian': expected little or big, got 'middle'"}},
        {"spacings_two.nrrd", {"field 'spacings': expected 3 values, got 2"}},
        {"space_directions_2d_vector.nrrd", {"field 'space directions': expected 3 components per vector, got 2"}},
        {"min_not_a_number.nrrd", {"field 'min': expected a number, got 'low'"}},
        {"line_without_colon.nrrd", {"line 6: expected 'field: value'"}},
        {"byte_skip_negative.nrrd", {"field 'byte skip': must be -1 or at least 0, got -2"}},
        {"byte_skip_gzip_minus_one.nrrd", {"field 'byte skip': -1 is only allowed with raw encoding"}},
        {"no_blank_line.nrrd", {"no_blank_line.nrrd", "no blank line before attached data"}},
        {"attached_short.nrrd", {"attached_short.nrrd: has 162 bytes", "needs 512 bytes of voxels from offset 62"}},
        {"attached_long.nrrd", {"attached_long.nrrd: has 662 bytes, 88 more than the 512 bytes of voxels"}},
        {"gzip_corrupt.nrrd", {"gzip_corrupt.nrrd: gzip data are corrupt"}},
        {"gzip_short.nrrd", {"gzip_short.nrrd: gzip data end early: got 300 of 512 bytes"}},
        {"data_list.nhdr", {"data_list.nhdr: field 'data file': lists and numbered patterns"}},
        {"data_missing.nhdr", {"no_such_data.raw: cannot open (No such file or directory)"}},
        {"data_is_directory.nhdr", {"a_directory: is a directory, expected a data file"}},
        {"data_short.nhdr", {"data_short.bin: has 100 bytes, but data_short.nhdr needs 512 bytes"}},
        {"data_long.nhdr", {"data_long.bin: has 612 bytes, 100 more than the 512 bytes of voxels", "data_long.nhdr"}},
        {"byte_skip_past_end.nhdr", {"data_exact.bin: has 512 bytes", "from offset 100000"}},
        {"line_skip_past_end.nhdr", {"data_exact.bin: field 'line skip': the file has fewer than 1000 lines"}},
        {"raw_short_8x8x8_uint8.raw", {"raw_short_8x8x8_uint8.raw: has 100 bytes, a 8x8x8 uint8 volume needs 512"}},
        {"raw_long_8x8x8_uint8.raw", {"raw_long_8x8x8_uint8.raw: has 513 bytes, a 8x8x8 uint8 volume needs 512"}},
        {"raw_unnamed.raw", {"raw_unnamed.raw: a raw file needs its sizes and type"}},
        // Hardening (issue 15): gzip checked as gzip checks it, headers never cut or doubled.
        {"gzip_crc_flipped.nrrd", {"gzip_crc_flipped.nrrd: gzip data are corrupt (incorrect data check)"}},
        {"gzip_isize_flipped.nrrd", {"gzip_isize_flipped.nrrd: gzip data are corrupt (incorrect length check)"}},
        {"gzip_payload_flipped.nrrd", {"gzip_payload_flipped.nrrd: gzip data are corrupt"}},
        {"gzip_long.nrrd", {"gzip_long.nrrd: gzip data inflate to more than the 512 bytes of voxels"}},
        {"gzip_trailing_garbage.nrrd", {"gzip_trailing_garbage.nrrd: 8 bytes after the end of the gzip data"}},
        {"gzip_no_trailer.nrrd", {"gzip_no_trailer.nrrd: gzip data end before the trailer of member 1"}},
        {"field_twice.nrrd", {"field_twice.nrrd: field 'sizes': given twice (lines 4 and 6); it may appear once"}},
        {"bom.nrrd", {"bom.nrrd: starts with a UTF-8 byte-order mark"}},
        {"space_directions_infinite.nrrd", {"space_directions_infinite.nrrd: field 'space directions': component 'inf' is not finite"}},
        {"spacing_infinite.nrrd", {"spacing_infinite.nrrd: field 'spacings': 'inf' is not a spacing"}},
        {"min_above_max.nrrd", {"min_above_max.nrrd: field 'min': 10.000000 is above max 2.000000"}},
        {"raw_8x8x8_complex.raw", {"raw_8x8x8_complex.raw: the type 'complex' in the name is unknown"}},
        {"raw_99999999x99999999x99999999_uint8.raw", {"the sizes 99999999x99999999x99999999 in the name are zero or overflow"}},
        // The other formats (written by tests/data/formats/make_bad.py from the real tools' files).
        {"fmt_vti_truncated.vti", {"fmt_vti_truncated.vti: array 'rho': a compressed data block claims 15 blocks, more than its 40 bytes can hold"}},
        {"fmt_vti_bad_zlib.vti", {"fmt_vti_bad_zlib.vti: compressed block 0 of 15 does not inflate (corrupt)"}},
        {"fmt_vti_block_size_lies.vti", {"fmt_vti_block_size_lies.vti: array 'rho': compressed data blocks hold", "the array needs 3840"}},
        {"fmt_vti_not_xml.vti", {"fmt_vti_not_xml.vti: not well-formed XML"}},
        {"fmt_vti_lz4.vti", {"fmt_vti_lz4.vti: compressor 'vtkLZ4DataCompressor' (only vtkZLibDataCompressor is read)"}},
        {"fmt_vti_int64.vti", {"fmt_vti_int64.vti: array 'rho': type 'Int64'", "64-bit integers are not"}},
        {"fmt_vti_polydata.vti", {"fmt_vti_polydata.vti: VTKFile type 'PolyData' (only ImageData is a volume)"}},
        {"fmt_vti_ascii_short.vti", {"fmt_vti_ascii_short.vti: array 'rho': holds 959 ASCII values, the array needs 960"}},
        {"fmt_vti_ascii_long.vti", {"tvvr: fmt_vti_ascii_long.vti: array 'rho': holds more ASCII values than the 960 its extent and 1 component need\n"}},
        {"fmt_vti_ascii_word.vti", {"fmt_vti_ascii_word.vti: value", "is not a number: 'zero'"}},
        {"fmt_missing.pvd", {"fmt_missing.pvd: names fmt_nowhere.vti, which does not exist"}},
        {"fmt_same_time.pvd", {"fmt_same_time.pvd: two files have the time 1"}},
        {"fmt_series_no_time.vti.series", {"fmt_series_no_time.vti.series: fmt_step.vti: \"time\" is missing or not a number"}},
        {"fmt_mixed", {"step 1 (fmt_mixed/a_1.vti) is 12x10x7 float, but the first step (fmt_mixed/a_0.vti) is 12x10x8 float"}},
        {"fmt_legacy_truncated.vtk", {"fmt_legacy_truncated.vtk: line 10: array 'rho' needs 3840 bytes", "(truncated?)"}},
        {"fmt_legacy_unstructured.vtk", {"fmt_legacy_unstructured.vtk: line 4: DATASET UNSTRUCTURED_GRID (only STRUCTURED_POINTS is a volume)"}},
        {"fmt_legacy_points.vtk", {"fmt_legacy_points.vtk: line 8: POINT_DATA 961, but DIMENSIONS give 960 points"}},
        {"fmt_legacy_magic.vtk", {"fmt_legacy_magic.vtk: not a legacy VTK file"}},
        {"fmt_bov_short.bov", {"fmt_rho.dat: has 3840 bytes, but fmt_bov_short.bov needs 4320 bytes from offset 0"}},
        {"fmt_bov_no_file.bov", {"fmt_bov_no_file.bov: DATA_FILE: missing"}},
        {"fmt_bov_format.bov", {"fmt_bov_format.bov: DATA_FORMAT: 'COMPLEX_FLOAT'"}},
        {"fmt_bov_size_word.bov", {"fmt_bov_size_word.bov: DATA_SIZE: expected an integer, got 'ten'"}},
        {"fmt_truncated.nc", {"fmt_truncated.nc: libnetcdf cannot open it"}},
        {"fmt_text.nc", {"fmt_text.nc: libnetcdf cannot open it"}},
        {"fmt_two_vars.nc", {"fmt_two_vars.nc: give the variable with --var NAME (variables that fit: temp(time=3,z=8,y=10,x=12), salt("}},
        {"fmt_truncated.h5", {"fmt_truncated.h5: libhdf5 cannot open it"}},
        {"fmt_text.h5", {"fmt_text.h5: not an HDF5 file"}},
        {"fmt_two_sets.h5", {"fmt_two_sets.h5: give the dataset with --var /path (its 3-D/4-D datasets: /fields/density (8x10x12), /fields/pressure (8x10x12))"}},
        {"fmt_4d_no_kinds.nrrd", {"fmt_4d_no_kinds.nrrd: field 'kinds': a 4-D volume needs 'time' as the kind of its last axis (or --time-axis)"}},
        // The shared header rules (src/volume/header_lines.hpp, issue 15) in BOV and legacy VTK.
        {"fmt_bov_twice.bov", {"tvvr: fmt_bov_twice.bov: DATA_SIZE: given twice (lines 4 and 11); it may appear once\n"}},
        {"fmt_bov_bom.bov", {"tvvr: fmt_bov_bom.bov: starts with a UTF-8 byte-order mark (EF BB BF), invisible in most editors; a BOV header is plain ASCII: save it without the mark\n"}},
        {"fmt_bov_size_overflow.bov", {"tvvr: fmt_bov_size_overflow.bov: DATA_SIZE: the voxel count overflows 64 bits\n"}},
        {"fmt_bov_size_huge.bov", {"tvvr: fmt_bov_size_huge.bov: DATA_SIZE: '99999999999999999999' is out of range (64-bit integers)\n"}},
        {"fmt_bov_offset_huge.bov", {"tvvr: fmt_bov_offset_huge.bov: BYTE_OFFSET: '18446744073709551615' is out of range (64-bit integers)\n"}},
        {"fmt_bov_offset_negative.bov", {"tvvr: fmt_bov_offset_negative.bov: BYTE_OFFSET: must be at least 0, got -1\n"}},
        {"fmt_bov_offset_past_end.bov", {"tvvr: fmt_rho.dat: has 3840 bytes, but fmt_bov_offset_past_end.bov needs 3840 bytes from offset 9223372036854775807\n"}},
        {"fmt_bov_space.bov", {"tvvr: no such data.dat: cannot open (No such file or directory)\n"}},
        {"fmt_legacy_twice.vtk", {"tvvr: fmt_legacy_twice.vtk: DIMENSIONS: given twice (lines 5 and 8); it may appear once\n"}},
        {"fmt_legacy_spacing_twice.vtk", {"tvvr: fmt_legacy_spacing_twice.vtk: ASPECT_RATIO: given twice (lines 6 and 8); it may appear once\n"}},
        {"fmt_legacy_array_twice.vtk", {"tvvr: fmt_legacy_array_twice.vtk: array 'rho': given twice (lines 9 and 12); it may appear once\n"}},
        {"fmt_legacy_bom.vtk", {"tvvr: fmt_legacy_bom.vtk: starts with a UTF-8 byte-order mark (EF BB BF), invisible in most editors; a legacy VTK header is plain ASCII: save it without the mark\n"}},
        {"fmt_legacy_dims_overflow.vtk", {"tvvr: fmt_legacy_dims_overflow.vtk: line 5: DIMENSIONS: the voxel count overflows 64 bits\n"}},
        {"fmt_legacy_points_huge.vtk", {"tvvr: fmt_legacy_points_huge.vtk: line 8: POINT_DATA: '99999999999999999999' is out of range (64-bit integers)\n"}},
        {"fmt_legacy_origin_infinite.vtk", {"tvvr: fmt_legacy_origin_infinite.vtk: line 7: ORIGIN: 'inf' is not finite\n"}},
        // VTK XML and collections through pugixml: what it accepts that XML is not, and the numbers it read leniently.
        {"fmt_vti_attribute_twice.vti", {"tvvr: fmt_vti_attribute_twice.vti: element <DataArray> has the attribute 'Name' twice (not well-formed XML)\n"}},
        {"fmt_vti_offset_word.vti", {"tvvr: fmt_vti_offset_word.vti: array 'rho': offset: expected an integer, got 'abc'\n"}},
        {"fmt_vti_offset_negative.vti", {"tvvr: fmt_vti_offset_negative.vti: array 'rho': offset: must be 0..9223372036854775807, got -1\n"}},
        {"fmt_vti_offset_trailing.vti", {"tvvr: fmt_vti_offset_trailing.vti: array 'rho': offset: expected an integer, got '6780abc'\n"}},
        {"fmt_vti_offset_huge.vti", {"tvvr: fmt_vti_offset_huge.vti: array 'rho': offset: '18446744073709551615' is out of range (64-bit integers)\n"}},
        {"fmt_vti_offset_past_end.vti", {"tvvr: fmt_vti_offset_past_end.vti: array 'rho': offset 9223372036854775807 lies past the appended data\n"}},
        {"fmt_vti_extent_huge.vti", {"tvvr: fmt_vti_extent_huge.vti: WholeExtent: expected an integer, got '1e300'\n"}},
        {"fmt_vti_extent_overflow.vti", {"tvvr: fmt_vti_extent_overflow.vti: array 'rho': the voxel count overflows 64 bits\n"}},
        {"fmt_vti_components_word.vti", {"tvvr: fmt_vti_components_word.vti: array 'rho': NumberOfComponents: expected an integer, got '1x'\n"}},
        {"fmt_vti_spacing_infinite.vti", {"tvvr: fmt_vti_spacing_infinite.vti: Spacing: 'inf' is not finite\n"}},
        {"fmt_pvd_attribute_twice.pvd", {"tvvr: fmt_pvd_attribute_twice.pvd: element <DataSet> has the attribute 'timestep' twice (not well-formed XML)\n"}},
        {"fmt_pvd_time_nan.pvd", {"tvvr: fmt_pvd_time_nan.pvd: fmt_step.vti: time 'nan' is not finite\n"}},
        // Times and virtual datasets (issues 27, 31; written by tests/data/formats/make_cf.py).
        {"fmt_cf_coords_uneven.nc", {"tvvr: fmt_cf_coords_uneven.nc: coordinate variable 'x' is not evenly spaced (a rectilinear axis; tvvr renders uniform grids)\n"}},
        {"fmt_cf_time_nan.nc", {"tvvr: fmt_cf_time_nan.nc: step 1 has the time nan: a series' times must be finite\n"}},
        {"fmt_cf_time_decreasing.nc", {"tvvr: fmt_cf_time_decreasing.nc: step 2 has the time 0.25, not after step 1's 0.75: a series' times must increase\n"}},
        {"fmt_cf_time_repeated.nc", {"tvvr: fmt_cf_time_repeated.nc: step 2 has the time 0.25, not after step 1's 0.25: a series' times must increase\n"}},
        {"fmt_cf_time_repeated.h5", {"tvvr: fmt_cf_time_repeated.h5: step 2 has the time 0.25, not after step 1's 0.25: a series' times must increase\n"}},
        {"fmt_cf_times_files", {"tvvr: fmt_cf_times_files/step_1.nc: step 1 has the time 0.25, not after step 0's 0.5 (fmt_cf_times_files/step_0.nc): a series' times must increase\n"}},
        {"fmt_cf_vds_missing.h5", {"tvvr: fmt_cf_vds_missing.h5: /rho: virtual source 0 (fmt_cf_vds_nowhere.h5, dataset data): fmt_cf_vds_nowhere.h5 is missing (libhdf5 would draw the fill value)\n"}},
        // Geometry and the series rules of directories (issue 27; tests/data/formats/make_geometry.py).
        {"fmt_spacing_huge.nc", {"tvvr: fmt_spacing_huge.nc: spacing 1e+200 1 1: the renderer's float coordinates hold spacings from 1e-30 to 1e+30\n"}},
        {"fmt_two_formats", {"tvvr: fmt_two_formats: holds VTK XML ImageData files (a_0.vti) and raw files (a_1_12x10x8_float32.raw): a series is of one format; choose one with a glob (fmt_two_formats/*.vti)\n"}},
        {"fmt_two_collections", {"tvvr: fmt_two_collections: holds 2 collections (a.pvd, b.pvd): name the one to read\n"}},
        {"fmt_cf_vds_no_dataset.h5", {"tvvr: fmt_cf_vds_no_dataset.h5: /rho: virtual source 0 (fmt_cf_vds_source.h5, dataset absent): fmt_cf_vds_source.h5 has no dataset absent (libhdf5 would draw the fill value)\n"}},
    };
    std::vector<bad_case> cases;
    for (const auto& f : files) cases.push_back({f.file, {"render", f.file, "-o", "OUT", "-q", "-P", "2"}, f.expect, {}});
    return cases;
}

std::vector<bad_case> generated_cases() {
    std::vector<bad_case> cases;
    // Unreadable inputs. Tests run as root, so chmod 000 would not stop a read; these cannot be read
    // by anyone: a FIFO (opening it would block forever), /proc/self/mem (reads at offset 0 fail with EIO).
    cases.push_back({"a FIFO as a step", {"render", "step.nrrd", "-o", "OUT", "-q"},
                     {"step.nrrd: is not a regular file (a FIFO, socket or device)"},
                     [](const fs::path& d) { BOOST_TEST_REQUIRE(mkfifo((d / "step.nrrd").c_str(), 0644) == 0); }});
    cases.push_back({"a FIFO among the steps of a folder", {"render", "steps", "-o", "OUT", "-q"},
                     {"steps/step_2.nrrd: is not a regular file"}, [](const fs::path& d) {
                         fs::create_directory(d / "steps");
                         write_step(d / "steps/step_1.nrrd", "uchar", 8, 1);
                         BOOST_TEST_REQUIRE(mkfifo((d / "steps/step_2.nrrd").c_str(), 0644) == 0);
                     }});
    cases.push_back({"a FIFO as the data file", {"render", "fifo_data.nhdr", "-o", "OUT", "-q"},
                     {"data.fifo: is not a regular file"}, [](const fs::path& d) {
                         write_bytes(d / "fifo_data.nhdr", header("uchar", "8 8 8", "data file: data.fifo\n"));
                         BOOST_TEST_REQUIRE(mkfifo((d / "data.fifo").c_str(), 0644) == 0);
                     }});
    cases.push_back({"an unreadable step (/proc/self/mem)", {"render", "mem.nrrd", "-o", "OUT", "-q"}, {"mem.nrrd: cannot read"},
                     [](const fs::path& d) { fs::create_symlink("/proc/self/mem", d / "mem.nrrd"); }});
    cases.push_back({"a dangling link as a step", {"render", "gone.nrrd", "-o", "OUT", "-q"}, {"gone.nrrd: no such file or directory"},
                     [](const fs::path& d) { fs::create_symlink(d / "nowhere.nrrd", d / "gone.nrrd"); }});
    cases.push_back({"a directory where a step is expected", {"render", "steps", "-o", "OUT", "-q"},
                     {"steps/step_2.nrrd: is a directory, expected a volume file"}, [](const fs::path& d) {
                         fs::create_directories(d / "steps/step_2.nrrd");
                         write_step(d / "steps/step_1.nrrd", "uchar", 8, 1);
                     }});
    cases.push_back({"a missing input", {"render", "nothing_here.nrrd", "-o", "OUT", "-q"}, {"nothing_here.nrrd: no such file or directory"}, {}});
    cases.push_back({"a folder without volumes", {"render", "a_directory", "-o", "OUT", "-q"}, {"a_directory: no volume files"}, {}});
    cases.push_back({"a glob that matches nothing", {"render", "zz_*.nrrd", "-o", "OUT", "-q"}, {"zz_*.nrrd: no volume files"}, {}});

    // Series whose steps disagree.
    cases.push_back({"steps of different sizes", {"render", "steps", "-o", "OUT", "-q"},
                     {"step 2 (steps/step_3.nrrd) is 6x6x6 uint8, but the first step (steps/step_1.nrrd) is 8x8x8 uint8"},
                     [](const fs::path& d) {
                         fs::create_directory(d / "steps");
                         write_step(d / "steps/step_1.nrrd", "uchar", 8, 1);
                         write_step(d / "steps/step_2.nrrd", "uchar", 8, 1);
                         write_step(d / "steps/step_3.nrrd", "uchar", 6, 1);
                     }});
    cases.push_back({"steps of different types", {"render", "steps", "-o", "OUT", "-q"},
                     {"step 1 (steps/step_10.nrrd) is 8x8x8 float, but the first step (steps/step_9.nrrd) is 8x8x8 uint8"},
                     [](const fs::path& d) {
                         fs::create_directory(d / "steps");
                         write_step(d / "steps/step_9.nrrd", "uchar", 8, 1);
                         write_step(d / "steps/step_10.nrrd", "float", 8, 4);
                     }});

    // Sizes within the header limit, but more than this machine can hold: refused before any read
    // (the data file is sparse: it takes no disk). With --readahead 1000 the pool alone asks for
    // about 60 TiB, more than any machine this runs on.
    cases.push_back({"a step needing more memory than the machine has", {"render", "huge.nhdr", "-o", "OUT", "-q", "--readahead", "1000"},
                     {"huge.nhdr: ", "bytes", "more than this machine's"}, [](const fs::path& d) {
                         write_bytes(d / "huge.nhdr", header("uchar", "4096 4096 3840", "data file: huge.raw\n"));
                         const int fd = ::open((d / "huge.raw").c_str(), O_WRONLY | O_CREAT, 0644);
                         BOOST_TEST_REQUIRE(fd >= 0);
                         BOOST_TEST_REQUIRE(ftruncate(fd, std::int64_t{4096} * 4096 * 3840) == 0);
                         ::close(fd);
                     }});

    cases.push_back({"a file name with a newline and an escape", {"render", "bad\nname\x1b[31m.nrrd", "-o", "OUT", "-q"},
                     {"bad\\nname\\x1B[31m.nrrd: field 'sizes': given twice"}, [](const fs::path& d) {
                         fs::copy_file(d / "field_twice.nrrd", d / "bad\nname\x1b[31m.nrrd");
                     }});
    cases.push_back({"a header longer than the limit", {"render", "long.nrrd", "-o", "OUT", "-q"},
                     {"long.nrrd: the header is longer than the limit of 1048576 bytes"}, [](const fs::path& d) {
                         std::string text = header("uchar", "8 8 8");
                         while (text.size() < (1u << 20) + 100) text += "# " + std::string(60, 'c') + "\n";
                         write_bytes(d / "long.nrrd", text + "\n" + std::string(512, '\1'));
                     }});
    // The shared header rules in the formats whose files cannot sit in git as they are: a header
    // past the 1 MiB limit (BOV read 64 KiB and dropped the keys after them; legacy VTK had no
    // limit on its lines), a UTF-16 mark, control characters in a file name and in a data file name.
    const std::string limit_msg = ": the header is longer than the limit of 1048576 bytes\n";
    cases.push_back({"a BOV header longer than the limit", {"render", "long.bov", "-o", "OUT", "-q"}, {"tvvr: long.bov" + limit_msg},
                     [](const fs::path& d) {
                         std::string text = "DATA_FILE: fmt_rho.dat\nDATA_SIZE: 12 10 8\n";
                         while (text.size() <= (1u << 20)) text += "# " + std::string(70, 'c') + "\n";
                         write_bytes(d / "long.bov", text + "DATA_FORMAT: FLOAT\n");  // a cut would lose it
                     }});
    cases.push_back({"a legacy VTK header longer than the limit", {"render", "long.vtk", "-o", "OUT", "-q"}, {"tvvr: long.vtk" + limit_msg},
                     [](const fs::path& d) {
                         std::string text = "# vtk DataFile Version 3.0\n" + std::string((1u << 20) + 10, 't') + "\nASCII\n";
                         write_bytes(d / "long.vtk", text);
                     }});
    cases.push_back({"a UTF-16 BOV header", {"render", "utf16.bov", "-o", "OUT", "-q"},
                     {"tvvr: utf16.bov: starts with a UTF-16 byte-order mark (FF FE): the file is UTF-16 text; a BOV header is plain ASCII: save it as ASCII\n"},
                     [](const fs::path& d) {
                         std::string text = "\xFF\xFE";
                         for (char c : std::string("DATA_FILE: fmt_rho.dat\n")) text += std::string{c, '\0'};
                         write_bytes(d / "utf16.bov", text);
                     }});
    cases.push_back({"a BOV file name with a newline and an escape", {"render", "bad\nname\x1b[31m.bov", "-o", "OUT", "-q"},
                     {"tvvr: bad\\nname\\x1B[31m.bov: DATA_SIZE: given twice (lines 4 and 11); it may appear once\n"},
                     [](const fs::path& d) { fs::copy_file(d / "fmt_bov_twice.bov", d / "bad\nname\x1b[31m.bov"); }});
    cases.push_back({"a BOV data file name with control characters", {"render", "ctl.bov", "-o", "OUT", "-q"},
                     {"tvvr: a\\x1B[2J\\x07 b.dat: cannot open (No such file or directory)\n"}, [](const fs::path& d) {
                         write_bytes(d / "ctl.bov", "DATA_FILE: a\x1b[2J\x07 b.dat\nDATA_SIZE: 12 10 8\nDATA_FORMAT: FLOAT\n");
                     }});
    cases.push_back({"a legacy VTK file name with a newline", {"render", "two\nlines.vtk", "-o", "OUT", "-q"},
                     {"tvvr: two\\nlines.vtk: DIMENSIONS: given twice (lines 5 and 8); it may appear once\n"},
                     [](const fs::path& d) { fs::copy_file(d / "fmt_legacy_twice.vtk", d / "two\nlines.vtk"); }});
    // Collections and container formats: a .vti.series nested 100 000 deep, a .pvd past its
    // 64 MiB limit (sparse: no disk), NetCDF and HDF5 files of a few KB whose sizes claim 2^63
    // voxels (each size within 2^31, the product wrapped: 2^63 x 4 bytes is 0 mod 2^64) and an
    // HDF5 dataset of 2^31 time steps (a descriptor each).
    cases.push_back({"a .vti.series nested 100 000 deep", {"render", "deep.vti.series", "-o", "OUT", "-q"},
                     {"tvvr: deep.vti.series: JSON nested deeper than 64 levels (the limit)\n"}, [](const fs::path& d) {
                         write_bytes(d / "deep.vti.series", "{\"files\": " + std::string(100000, '[') + std::string(100000, ']') + "}");
                     }});
    cases.push_back({"a .pvd longer than its limit", {"render", "big.pvd", "-o", "OUT", "-q"},
                     {"tvvr: big.pvd: 67108865 bytes, more than the limit of 67108864 for a collection file\n"}, [](const fs::path& d) {
                         const int fd = ::open((d / "big.pvd").c_str(), O_WRONLY | O_CREAT, 0644);
                         BOOST_TEST_REQUIRE(fd >= 0);
                         BOOST_TEST_REQUIRE(ftruncate(fd, (std::int64_t{64} << 20) + 1) == 0);
                         ::close(fd);
                     }});
    cases.push_back({"a NetCDF variable whose sizes overflow", {"render", "huge.nc", "-o", "OUT", "-q"},
                     {"tvvr: huge.nc: variable 'v': the voxel count overflows 64 bits\n"}, [](const fs::path& d) {
                         int nc = -1, dim[3], v = -1;
                         BOOST_TEST_REQUIRE(nc_create((d / "huge.nc").c_str(), NC_NETCDF4 | NC_CLOBBER, &nc) == NC_NOERR);
                         BOOST_TEST_REQUIRE(nc_def_dim(nc, "z", 2, &dim[0]) == NC_NOERR);
                         BOOST_TEST_REQUIRE(nc_def_dim(nc, "y", std::size_t{1} << 31, &dim[1]) == NC_NOERR);
                         BOOST_TEST_REQUIRE(nc_def_dim(nc, "x", std::size_t{1} << 31, &dim[2]) == NC_NOERR);
                         BOOST_TEST_REQUIRE(nc_def_var(nc, "v", NC_FLOAT, 3, dim, &v) == NC_NOERR);
                         const std::size_t chunk[3] = {1, 1, 1};
                         BOOST_TEST_REQUIRE(nc_def_var_chunking(nc, v, NC_CHUNKED, chunk) == NC_NOERR);
                         BOOST_TEST_REQUIRE(nc_def_var_fill(nc, v, NC_NOFILL, nullptr) == NC_NOERR);
                         BOOST_TEST_REQUIRE(nc_close(nc) == NC_NOERR);
                     }});
    auto hdf5_file = [](const fs::path& p, std::vector<hsize_t> dims) {
        const hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
        BOOST_TEST_REQUIRE(f >= 0);
        const hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
        const hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
        const std::vector<hsize_t> chunk(dims.size(), 1);
        H5Pset_chunk(pl, static_cast<int>(chunk.size()), chunk.data());
        H5Pset_fill_time(pl, H5D_FILL_TIME_NEVER);
        const hid_t ds = H5Dcreate2(f, "/v", H5T_NATIVE_FLOAT, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
        BOOST_TEST_REQUIRE(ds >= 0);
        H5Dclose(ds);
        H5Pclose(pl);
        H5Sclose(sp);
        H5Fclose(f);
    };
    cases.push_back({"an HDF5 dataset whose sizes overflow", {"render", "huge.h5", "-o", "OUT", "-q"},
                     {"tvvr: huge.h5: /v: the voxel count overflows 64 bits\n"},
                     [hdf5_file](const fs::path& d) { hdf5_file(d / "huge.h5", {2, hsize_t{1} << 31, hsize_t{1} << 31}); }});
    cases.push_back({"an HDF5 dataset of 2^31 time steps", {"render", "steps.h5", "-o", "OUT", "-q"},
                     {"tvvr: steps.h5: /v: 2147483648 time steps, more than the limit of 1048576 in one file\n"},
                     [hdf5_file](const fs::path& d) { hdf5_file(d / "steps.h5", {hsize_t{1} << 31, 2, 2, 2}); }});
    return cases;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(bad_inputs)

BOOST_AUTO_TEST_CASE(every_bad_input_of_the_corpus_gives_one_line_naming_the_file_and_a_nonzero_exit) {
    const auto cases = corpus_cases();
    BOOST_TEST(cases.size() >= 30u);
    for (const auto& c : cases) check_case(c);
}

BOOST_AUTO_TEST_CASE(unreadable_missing_disagreeing_and_oversized_inputs_give_one_line_each) {
    for (const auto& c : generated_cases()) check_case(c);
}

BOOST_AUTO_TEST_CASE(nan_and_infinity_in_float_data_render_transparent_with_one_warning_that_counts_them) {
    case_dir dir;
    // 16^3 float: a solid block of 1.0 (opaque under "grayscale") in which 7 voxels are NaN,
    // 3 are +inf and 2 are -inf, over two steps.
    constexpr int n = 16;
    std::vector<float> v(n * n * n, 1.0f);
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const int nan_at[] = {0, 1, 100, 2000, 2001, 3000, 4095}, pinf_at[] = {5, 500, 1500}, ninf_at[] = {7, 777};
    for (int i : nan_at) v[static_cast<std::size_t>(i)] = nan;
    for (int i : pinf_at) v[static_cast<std::size_t>(i)] = inf;
    for (int i : ninf_at) v[static_cast<std::size_t>(i)] = -inf;
    fs::create_directory(dir.path / "steps");
    for (int s = 0; s < 2; ++s)
        write_bytes(dir.path / ("steps/step_" + std::to_string(s) + ".nrrd"), header("float", "16 16 16") + "\n" + voxels_of(v));
    const outcome o = run_tvvr({"render", "steps", "-o", "out", "-q", "-P", "2", "--tf", "grayscale", "--range", "0,1",
                                "--image", "32x32", "--format", "png"},
                               dir.path);
    BOOST_TEST(o.exited);
    BOOST_TEST(o.status == 0, o.err);
    BOOST_TEST(count_lines(o.err) == 1u, o.err);
    BOOST_TEST(o.err.find("tvvr: steps: 24 voxels were masked (NaN or infinite; fill values are NaN) over 2 frames; they are "
                          "transparent: the colour map \"grayscale\" has no NanColor") != std::string::npos,
               o.err);
    BOOST_TEST(fs::exists(dir.path / "out/frame_0000.png"));
    BOOST_TEST(fs::exists(dir.path / "out/frame_0001.png"));
}

BOOST_AUTO_TEST_SUITE_END()
