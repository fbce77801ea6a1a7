// HDF5 through libhdf5 (and its file-image API from hdf5_hl for chunked/filtered datasets): a
// 3-D dataset per file, or a 4-D one with time first. A contiguous, unfiltered dataset is a plain
// (offset, length) read per step (raw_bytes); a chunked or filtered one is read whole through the
// I/O manager and decoded by libhdf5 from memory (hdf5_dataset::decode).
// libhdf5 (Debian's serial build) is not thread-safe: only the host thread and the tools call it.

#include <hdf5.h>
#include <hdf5_hl.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/error.hpp"
#include "common/shared_library.hpp"
#include "volume/header_lines.hpp"
#include "volume/reader.hpp"

namespace tvvr {
namespace fs = std::filesystem;
namespace {

// libhdf5 and libhdf5_hl, loaded on the first HDF5 file (common/shared_library.hpp): every call
// goes through h5(), and the native types (the header's H5T_NATIVE_* read variables of the
// library after H5open) through h5().native.
#define TVVR_HDF5_FUNCTIONS(X) \
    X(H5Aclose) \
    X(H5Aexists) \
    X(H5Aget_space) \
    X(H5Aget_type) \
    X(H5Aopen) \
    X(H5Aread) \
    X(H5Dclose) \
    X(H5Dget_create_plist) \
    X(H5Dget_offset) \
    X(H5Dget_space) \
    X(H5Dget_type) \
    X(H5Dopen2) \
    X(H5Dread) \
    X(H5Eset_auto2) \
    X(H5Fclose) \
    X(H5Fis_hdf5) \
    X(H5Fopen) \
    X(H5Lexists) \
    X(H5Lvisit) \
    X(H5Pclose) \
    X(H5Pget_layout) \
    X(H5Pget_nfilters) \
    X(H5Pget_virtual_count) \
    X(H5Pget_virtual_dsetname) \
    X(H5Pget_virtual_filename) \
    X(H5Sclose) \
    X(H5Screate_simple) \
    X(H5Sget_simple_extent_dims) \
    X(H5Sget_simple_extent_ndims) \
    X(H5Sget_simple_extent_npoints) \
    X(H5Sselect_hyperslab) \
    X(H5Tclose) \
    X(H5Tcopy) \
    X(H5Tget_class) \
    X(H5Tget_cset) \
    X(H5Tget_order) \
    X(H5Tget_sign) \
    X(H5Tget_size) \
    X(H5Tis_variable_str) \
    X(H5Tset_cset) \
    X(H5Tset_size) \
    X(H5free_memory) \
    X(H5check_version) \
    X(H5open)
#define TVVR_HDF5_HL_FUNCTIONS(X) X(H5LTopen_file_image)
#define TVVR_HDF5_TYPES(X) \
    X(H5T_C_S1_g) \
    X(H5T_NATIVE_DOUBLE_g) \
    X(H5T_NATIVE_FLOAT_g) \
    X(H5T_NATIVE_INT_g) \
    X(H5T_NATIVE_SCHAR_g) \
    X(H5T_NATIVE_SHORT_g) \
    X(H5T_NATIVE_UCHAR_g) \
    X(H5T_NATIVE_UINT_g) \
    X(H5T_NATIVE_USHORT_g)

struct hdf5_api {
#define TVVR_MEMBER(name) decltype(&::name) name;
    TVVR_HDF5_FUNCTIONS(TVVR_MEMBER)
    TVVR_HDF5_HL_FUNCTIONS(TVVR_MEMBER)
#undef TVVR_MEMBER
#define TVVR_MEMBER(name) hid_t* name;
    TVVR_HDF5_TYPES(TVVR_MEMBER)
#undef TVVR_MEMBER
    // A native type: H5T_NATIVE_FLOAT is native(H5T_NATIVE_FLOAT_g), the header's macro without
    // its H5open (done once, at loading; tvvr never closes the library).
    hid_t native(const hid_t* type) const { return *type; }
};

// H5F_ACC_RDONLY without the header's H5check and H5open calls (done once, at loading).
constexpr unsigned read_only = 0x0000u;

const hdf5_api& h5() {
    static const hdf5_api api = [] {
        const std::string purpose = "cannot read HDF5 files";
        const shared_library lib(TVVR_HDF5_SONAME, purpose), hl(TVVR_HDF5_HL_SONAME, purpose);
        hdf5_api a{};
#define TVVR_LOAD(name) lib.load(#name, a.name);
        TVVR_HDF5_FUNCTIONS(TVVR_LOAD)
        TVVR_HDF5_TYPES(TVVR_LOAD)
#undef TVVR_LOAD
#define TVVR_LOAD(name) hl.load(#name, a.name);
        TVVR_HDF5_HL_FUNCTIONS(TVVR_LOAD)
#undef TVVR_LOAD
        // What the header's H5check does: the library must be the one tvvr was built with.
        if (a.H5open() < 0 || a.H5check_version(H5_VERS_MAJOR, H5_VERS_MINOR, H5_VERS_RELEASE) < 0)
            throw error(purpose + ": " + TVVR_HDF5_SONAME + " is not HDF5 " + std::to_string(H5_VERS_MAJOR) + "." +
                        std::to_string(H5_VERS_MINOR));
        // Errors become our messages, not HDF5's stack dumps on stderr.
        a.H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        return a;
    }();
    return api;
}

// An hid_t closed by its own close function.
struct handle {
    hid_t id = -1;
    herr_t (*close)(hid_t) = nullptr;
    handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
    handle(const handle&) = delete;
    handle& operator=(const handle&) = delete;
    ~handle() {
        if (id >= 0 && close) close(id);
    }
    explicit operator bool() const { return id >= 0; }
};


std::optional<scalar_type> type_of(hid_t t) {
    const H5T_class_t c = h5().H5Tget_class(t);
    const std::size_t size = h5().H5Tget_size(t);
    if (c == H5T_FLOAT) {
        if (size == 4) return scalar_type::f32;
        if (size == 8) return scalar_type::f64;
    } else if (c == H5T_INTEGER) {
        const bool sign = h5().H5Tget_sign(t) == H5T_SGN_2;
        if (size == 1) return sign ? scalar_type::i8 : scalar_type::u8;
        if (size == 2) return sign ? scalar_type::i16 : scalar_type::u16;
        if (size == 4) return sign ? scalar_type::i32 : scalar_type::u32;
    }
    return std::nullopt;
}

hid_t native_of(scalar_type t) {
    switch (t) {
        case scalar_type::i8: return h5().native(h5().H5T_NATIVE_SCHAR_g);
        case scalar_type::u8: return h5().native(h5().H5T_NATIVE_UCHAR_g);
        case scalar_type::i16: return h5().native(h5().H5T_NATIVE_SHORT_g);
        case scalar_type::u16: return h5().native(h5().H5T_NATIVE_USHORT_g);
        case scalar_type::i32: return h5().native(h5().H5T_NATIVE_INT_g);
        case scalar_type::u32: return h5().native(h5().H5T_NATIVE_UINT_g);
        case scalar_type::f32: return h5().native(h5().H5T_NATIVE_FLOAT_g);
        case scalar_type::f64: return h5().native(h5().H5T_NATIVE_DOUBLE_g);
    }
    return h5().native(h5().H5T_NATIVE_UCHAR_g);
}

struct candidate {
    std::string path;
    int rank = 0;
    std::string shape;
    scalar_type type = scalar_type::u8;
};

// Every dataset of rank 3 or 4 with a type tvvr reads.
herr_t visit(hid_t g, const char* name, const H5L_info_t* info, void* data) {
    if (info->type != H5L_TYPE_HARD) return 0;
    handle ds(h5().H5Dopen2(g, name, H5P_DEFAULT), h5().H5Dclose);
    if (!ds) return 0;
    handle sp(h5().H5Dget_space(ds.id), h5().H5Sclose);
    handle ty(h5().H5Dget_type(ds.id), h5().H5Tclose);
    const int rank = h5().H5Sget_simple_extent_ndims(sp.id);
    if ((rank == 3 || rank == 4) && type_of(ty.id)) {
        hsize_t d[4];
        h5().H5Sget_simple_extent_dims(sp.id, d, nullptr);
        std::string shape;
        for (int i = 0; i < rank; ++i) shape += (i ? "x" : "") + std::to_string(d[i]);
        static_cast<std::vector<candidate>*>(data)->push_back({"/" + std::string(name), rank, shape, *type_of(ty.id)});
    }
    return 0;
}

std::string listing(const std::vector<candidate>& c) {
    if (c.empty()) return "it has no 3-D or 4-D numeric dataset";
    std::string s = "its 3-D/4-D datasets: ";
    for (std::size_t i = 0; i < c.size(); ++i) s += (i ? ", " : "") + c[i].path + " (" + c[i].shape + ")";
    return s;
}

// A numeric attribute of `obj` with `n` values, as doubles.
std::optional<std::vector<double>> attribute(hid_t obj, const char* name, std::size_t n) {
    if (h5().H5Aexists(obj, name) <= 0) return std::nullopt;
    handle a(h5().H5Aopen(obj, name, H5P_DEFAULT), h5().H5Aclose);
    handle sp(h5().H5Aget_space(a.id), h5().H5Sclose);
    if (!a || h5().H5Sget_simple_extent_npoints(sp.id) != static_cast<hssize_t>(n)) return std::nullopt;
    std::vector<double> v(n);
    if (h5().H5Aread(a.id, h5().native(h5().H5T_NATIVE_DOUBLE_g), v.data()) < 0) return std::nullopt;
    return v;
}

// A text attribute of `obj` (CF's "units"; h5py writes variable-length UTF-8 strings, other
// writers fixed-length ones), or "" when there is none or it is not one string.
std::string text_attribute(hid_t obj, const char* name) {
    if (h5().H5Aexists(obj, name) <= 0) return {};
    handle a(h5().H5Aopen(obj, name, H5P_DEFAULT), h5().H5Aclose);
    if (!a) return {};
    handle sp(h5().H5Aget_space(a.id), h5().H5Sclose);
    handle ty(h5().H5Aget_type(a.id), h5().H5Tclose);
    if (!ty || h5().H5Tget_class(ty.id) != H5T_STRING || h5().H5Sget_simple_extent_npoints(sp.id) != 1) return {};
    handle mem(h5().H5Tcopy(h5().native(h5().H5T_C_S1_g)), h5().H5Tclose);
    if (!mem || h5().H5Tset_cset(mem.id, h5().H5Tget_cset(ty.id)) < 0) return {};
    std::string text;
    if (h5().H5Tis_variable_str(ty.id) > 0) {
        char* p = nullptr;
        if (h5().H5Tset_size(mem.id, H5T_VARIABLE) < 0 || h5().H5Aread(a.id, mem.id, &p) < 0) return {};
        if (p) text = p;
        h5().H5free_memory(p);
    } else {
        const std::size_t n = h5().H5Tget_size(ty.id);
        if (n == 0 || n > 4096 || h5().H5Tset_size(mem.id, n) < 0) return {};
        text.assign(n, '\0');
        if (h5().H5Aread(a.id, mem.id, text.data()) < 0) return {};
        text.resize(std::strlen(text.c_str()));
    }
    return text.size() > 4096 ? std::string() : text;
}

// The file a virtual dataset's source name means, resolved as libhdf5 does for one without a
// prefix (H5Pset_virtual_prefix, HDF5_VDS_PREFIX: tvvr sets neither): "." is the virtual
// dataset's own file, an absolute name itself, a relative one beside the virtual file, else
// from the working directory.
fs::path virtual_source(const fs::path& vds, const std::string& name) {
    if (name == ".") return vds;
    const fs::path p(name);
    if (p.is_absolute()) return p;
    std::error_code ec;
    const fs::path beside = vds.parent_path() / p;
    if (fs::exists(beside, ec)) return beside;
    return p;
}

// libhdf5 renders a virtual dataset's missing source file or source dataset as the fill value,
// without a word: each mapping's source must be there, as a dataset of an HDF5 file. Names
// with printf-style patterns (unlimited virtual datasets: %b, %%) are refused: which files
// they mean depends on the extent libhdf5 finds.
void require_virtual_sources(hid_t dcpl, hid_t self, const fs::path& vds, const std::string& where) {
    size_t count = 0;
    if (h5().H5Pget_virtual_count(dcpl, &count) < 0) throw error(where + ": libhdf5 cannot list the virtual dataset's sources");
    auto text = [&](auto get, size_t i) {
        const ssize_t n = get(dcpl, i, nullptr, 0);
        if (n < 0 || n > 4096) throw error(where + ": libhdf5 cannot read the name of virtual source " + std::to_string(i));
        std::string s(static_cast<std::size_t>(n) + 1, '\0');
        get(dcpl, i, s.data(), s.size());
        s.resize(static_cast<std::size_t>(n));
        return s;
    };
    for (size_t i = 0; i < count; ++i) {
        const std::string file = text(h5().H5Pget_virtual_filename, i), set = text(h5().H5Pget_virtual_dsetname, i);
        const std::string source = "virtual source " + std::to_string(i) + " (" + file + ", dataset " + set + ")";
        if (file.find('%') != std::string::npos || set.find('%') != std::string::npos)
            throw error(where + ": " + source + " is a printf-style pattern (unlimited virtual datasets are not read)");
        hid_t in = self;
        handle other(-1, h5().H5Fclose);
        const fs::path p = virtual_source(vds, file);
        if (file != ".") {
            std::error_code ec;
            if (!fs::is_regular_file(p, ec))
                throw error(where + ": " + source + ": " + p.string() + " is missing (libhdf5 would draw the fill value)");
            other.id = h5().H5Fopen(p.c_str(), read_only, H5P_DEFAULT);
            if (!other) throw error(where + ": " + source + ": libhdf5 cannot open " + p.string());
            in = other.id;
        }
        if (h5().H5Lexists(in, set.c_str(), H5P_DEFAULT) <= 0)
            throw error(where + ": " + source + ": " + p.string() + " has no dataset " + set +
                        " (libhdf5 would draw the fill value)");
    }
}

}  // namespace

std::vector<described> describe_hdf5(const fs::path& path, const raw_options& opt) {
    library_for(path, h5);
    h5().H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // per thread, in a thread-safe libhdf5
    const std::string name = path.string();
    const std::uint64_t size = file_size_of(path);
    if (h5().H5Fis_hdf5(path.c_str()) <= 0) throw error(name + ": not an HDF5 file");
    handle file(h5().H5Fopen(path.c_str(), read_only, H5P_DEFAULT), h5().H5Fclose);
    if (!file) throw error(name + ": libhdf5 cannot open it (truncated or corrupt?)");
    std::vector<candidate> found;
    h5().H5Lvisit(file.id, H5_INDEX_NAME, H5_ITER_NATIVE, visit, &found);
    const variable_spec spec = parse_variable(opt.variable);
    std::string want = spec.name;
    if (want.empty()) {
        if (found.size() != 1 && !(opt.first_of_several && !found.empty()))
            throw error(name + ": give the dataset with --var /path (" + listing(found) + ")");
        want = found.front().path;
    }
    if (want.front() != '/') want = "/" + want;
    const auto hit = std::find_if(found.begin(), found.end(), [&](const candidate& c) { return c.path == want; });
    if (hit == found.end()) throw error(name + ": no 3-D or 4-D numeric dataset " + want + " (" + listing(found) + ")");
    handle ds(h5().H5Dopen2(file.id, want.c_str(), H5P_DEFAULT), h5().H5Dclose);
    handle sp(h5().H5Dget_space(ds.id), h5().H5Sclose);
    handle ty(h5().H5Dget_type(ds.id), h5().H5Tclose);
    const int rank = h5().H5Sget_simple_extent_ndims(sp.id);
    hsize_t shape[4] = {1, 1, 1, 1};
    h5().H5Sget_simple_extent_dims(sp.id, shape, nullptr);
    const int o = rank == 4 ? 1 : 0;  // C order: (time,) z, y, x
    described d;
    d.format = "HDF5";
    d.variable = want;
    for (const auto& c : found) {
        handle cds(h5().H5Dopen2(file.id, c.path.c_str(), H5P_DEFAULT), h5().H5Dclose);
        d.arrays.push_back({c.path, std::string(scalar_name(c.type)), 1, cds ? text_attribute(cds.id, "units") : "", c.shape, true});
    }
    for (hsize_t x : shape)
        if (x < 1 || x > (hsize_t{1} << 31)) throw error(name + ": " + want + " has an empty or too large dimension");
    d.dims = {static_cast<std::int64_t>(shape[o + 2]), static_cast<std::int64_t>(shape[o + 1]),
              static_cast<std::int64_t>(shape[o])};
    const std::string where = name + ": " + want;
    choose_component(d, *type_of(ty.id), 1, spec, where);
    apply_cf_attributes(d, [&](const char* a, std::size_t n) { return attribute(ds.id, a, n); }, where);
    d.units = text_attribute(ds.id, "units");
    if (auto s = attribute(ds.id, "spacing", 3))
        for (std::size_t a = 0; a < 3; ++a) d.spacing[a] = std::isfinite((*s)[a]) && (*s)[a] > 0 ? (*s)[a] : 1.0;
    if (auto s = attribute(ds.id, "origin", 3)) d.origin = {(*s)[0], (*s)[1], (*s)[2]};
    // A dataset that carries NetCDF's (CF) range attributes: the same rule as NetCDF's reader.
    std::optional<value_range> range;
    if (!attribute(ds.id, "scale_factor", 1) && !attribute(ds.id, "add_offset", 1)) {
        range = ordered_range(attribute(ds.id, "actual_range", 2));
        if (!range) range = ordered_range(attribute(ds.id, "valid_range", 2));
    }
    // Each size is at most 2^31, but their product is not: 2^31 x 2^31 x 4 wrapped to 0.
    const std::uint64_t step_bytes = checked_step_bytes(d.dims, scalar_size(d.file.stored), where);
    const std::int64_t steps = rank == 4 ? checked_step_count(static_cast<std::int64_t>(shape[0]), where) : 1;
    // Times: a 1-D dataset `time` beside the 4-D one (or at the root), else a `time` attribute.
    std::vector<std::optional<double>> times(static_cast<std::size_t>(steps));
    {
        const std::string dir = want.substr(0, want.rfind('/') + 1);
        for (const std::string& t : {dir + "time", std::string("/time")}) {
            if (h5().H5Lexists(file.id, t.c_str(), H5P_DEFAULT) <= 0) continue;
            handle td(h5().H5Dopen2(file.id, t.c_str(), H5P_DEFAULT), h5().H5Dclose);
            handle ts(h5().H5Dget_space(td.id), h5().H5Sclose);
            if (!td || h5().H5Sget_simple_extent_npoints(ts.id) != static_cast<hssize_t>(steps)) continue;
            std::vector<double> v(static_cast<std::size_t>(steps));
            if (h5().H5Dread(td.id, h5().native(h5().H5T_NATIVE_DOUBLE_g), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) continue;
            for (std::size_t i = 0; i < v.size(); ++i) times[i] = v[i];
            break;
        }
        if (steps == 1 && !times[0]) {
            if (auto a = attribute(ds.id, "time", 1)) times[0] = (*a)[0];
            else if (auto r = attribute(file.id, "time", 1)) times[0] = (*r)[0];
        }
    }
    handle dcpl(h5().H5Dget_create_plist(ds.id), h5().H5Pclose);
    const H5D_layout_t layout = h5().H5Pget_layout(dcpl.id);
    const bool plain = layout == H5D_CONTIGUOUS && h5().H5Pget_nfilters(dcpl.id) == 0;
    const bool is_virtual = layout == H5D_VIRTUAL;
    if (is_virtual) require_virtual_sources(dcpl.id, file.id, path, where);
    haddr_t base = HADDR_UNDEF;
    if (plain) {
        base = h5().H5Dget_offset(ds.id);
        if (base == HADDR_UNDEF) throw error(where + ": the dataset has no data in the file (never written)");
    }
    std::vector<described> out;
    for (std::int64_t t = 0; t < steps; ++t) {
        described e = d;
        step_file& f = e.file;
        f.source = f.data = path;
        f.time = times[static_cast<std::size_t>(t)];
        f.header_range = range;
        if (plain) {
            f.big_endian = h5().H5Tget_order(ty.id) == H5T_ORDER_BE;
            f.offset = static_cast<std::uint64_t>(base) + static_cast<std::uint64_t>(t) * step_bytes;
            f.length = step_bytes;
            require_bytes(path, f.offset, f.length, where);
        } else {
            hdf5_dataset h{{want, rank == 4 ? t : -1}};
            h.virtual_sources = is_virtual;
            f.enc = h;
            f.offset = 0;
            f.length = size;
        }
        out.push_back(std::move(e));
    }
    return out;
}

std::vector<std::byte> hdf5_dataset::decode(std::vector<std::byte> bytes, const step_file& f, std::uint64_t out_bytes) const {
    library_for(f.data, h5);
    // Errors become our messages, not HDF5's stack dumps on stderr: the automatic printing is
    // per thread in a thread-safe libhdf5 (Debian's), and this is the host thread.
    h5().H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const std::string where = f.data.string() + ": " + variable;
    // DONT_COPY: libhdf5 reads our buffer in place; DONT_RELEASE: it leaves freeing it to us. A
    // virtual dataset's values are in its sources, which libhdf5 finds by names relative to the
    // file's path: that file is opened by its path (the bytes read are its mappings only), and
    // the sources are checked again (one removed since the open would be drawn as fill).
    handle file(virtual_sources ? h5().H5Fopen(f.data.c_str(), read_only, H5P_DEFAULT)
                                : h5().H5LTopen_file_image(const_cast<std::byte*>(bytes.data()), bytes.size(),
                                                           H5LT_FILE_IMAGE_DONT_COPY | H5LT_FILE_IMAGE_DONT_RELEASE),
                h5().H5Fclose);
    if (!file) throw error(f.data.string() + ": libhdf5 cannot open the bytes read (the file changed or is corrupt)");
    handle ds(h5().H5Dopen2(file.id, variable.c_str(), H5P_DEFAULT), h5().H5Dclose);
    if (!ds) throw error(where + ": the dataset is gone (the file changed since it was opened)");
    if (virtual_sources) {
        handle dcpl(h5().H5Dget_create_plist(ds.id), h5().H5Pclose);
        require_virtual_sources(dcpl.id, file.id, f.data, where);
    }
    handle sp(h5().H5Dget_space(ds.id), h5().H5Sclose);
    const int rank = h5().H5Sget_simple_extent_ndims(sp.id);
    hsize_t shape[4] = {1, 1, 1, 1};
    h5().H5Sget_simple_extent_dims(sp.id, shape, nullptr);
    std::vector<std::byte> out(out_bytes);
    hsize_t count = 1;
    for (int i = 0; i < rank; ++i) count *= (time_index >= 0 && i == 0) ? 1 : shape[i];
    if (count * scalar_size(f.stored) != out_bytes) throw error(where + ": the dataset changed shape since it was opened");
    hid_t file_space = H5S_ALL;
    handle mem(h5().H5Screate_simple(1, &count, nullptr), h5().H5Sclose);
    if (time_index >= 0) {
        const hsize_t start[4] = {static_cast<hsize_t>(time_index), 0, 0, 0};
        const hsize_t block[4] = {1, shape[1], shape[2], shape[3]};
        if (h5().H5Sselect_hyperslab(sp.id, H5S_SELECT_SET, start, nullptr, block, nullptr) < 0)
            throw error(where + ": cannot select time index " + std::to_string(time_index));
        file_space = sp.id;
    }
    if (h5().H5Dread(ds.id, native_of(f.stored), time_index >= 0 ? mem.id : H5S_ALL, file_space, H5P_DEFAULT, out.data()) < 0)
        throw error(where + ": libhdf5 cannot read the data (a chunk does not inflate, or the file is truncated)");
    return out;
}

}  // namespace tvvr
