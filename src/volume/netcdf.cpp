// NetCDF through libnetcdf: classic, 64-bit offset and netCDF-4 files alike. A 3-D variable per
// file, or a 4-D one with its unlimited (time) dimension first. libnetcdf gives no file offsets,
// so a step is the whole file, read through the I/O manager and decoded by libnetcdf from memory
// (nc_open_mem: netcdf_variable::decode).

#include <netcdf.h>
#include <netcdf_mem.h>
#include <dlfcn.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <cmath>

#include "common/error.hpp"
#include "common/shared_library.hpp"
#include "volume/header_lines.hpp"
#include "volume/reader.hpp"

namespace tvvr {
namespace fs = std::filesystem;
namespace {

// libnetcdf, loaded on the first NetCDF file (common/shared_library.hpp): every call goes
// through netcdf().
#define TVVR_NETCDF_FUNCTIONS(X) \
    X(nc_close) \
    X(nc_get_att_double) \
    X(nc_get_att_text) \
    X(nc_get_var_double) \
    X(nc_get_vara_double) \
    X(nc_get_vara_float) \
    X(nc_get_vara_int) \
    X(nc_get_vara_schar) \
    X(nc_get_vara_short) \
    X(nc_get_vara_uchar) \
    X(nc_get_vara_uint) \
    X(nc_get_vara_ushort) \
    X(nc_inq_att) \
    X(nc_inq_dimlen) \
    X(nc_inq_dimname) \
    X(nc_inq_format) \
    X(nc_inq_nvars) \
    X(nc_inq_unlimdims) \
    X(nc_inq_var) \
    X(nc_inq_vardimid) \
    X(nc_inq_varid) \
    X(nc_inq_varndims) \
    X(nc_inq_vartype) \
    X(nc_open) \
    X(nc_open_mem) \
    X(nc_strerror)

struct netcdf_api {
#define TVVR_MEMBER(name) decltype(&::name) name;
    TVVR_NETCDF_FUNCTIONS(TVVR_MEMBER)
#undef TVVR_MEMBER
    // libnetcdf's own libhdf5 (netCDF-4 files are HDF5 files), when it has one: its automatic
    // error printing is switched off per thread (quiet_hdf5), as hdf5.cpp does for its calls.
    // libnetcdf switches it off only on the thread that initialises it, so a netCDF-4 step
    // decoded on the host thread printed 30-120 lines of HDF5-DIAG stacks for attributes it
    // probes and does not find.
    int (*H5Eset_auto2)(std::int64_t, void*, void*) = nullptr;
};

const netcdf_api& netcdf() {
    static const netcdf_api api = [] {
        const shared_library lib(TVVR_NETCDF_SONAME, "cannot read NetCDF files");
        netcdf_api a{};
#define TVVR_LOAD(name) lib.load(#name, a.name);
        TVVR_NETCDF_FUNCTIONS(TVVR_LOAD)
#undef TVVR_LOAD
        // Through libnetcdf's handle, so that the symbol is the libhdf5 libnetcdf itself uses.
        if (void* self = ::dlopen(TVVR_NETCDF_SONAME, RTLD_NOW | RTLD_LOCAL | RTLD_NOLOAD)) {
            a.H5Eset_auto2 = reinterpret_cast<int (*)(std::int64_t, void*, void*)>(::dlsym(self, "H5Eset_auto2"));
            ::dlclose(self);  // the library stays loaded: `lib` holds it
        }
        return a;
    }();
    return api;
}

// H5E_DEFAULT is 0 (hid_t, 64 bits): the calling thread's default error stack.
void quiet_hdf5() {
    if (netcdf().H5Eset_auto2) netcdf().H5Eset_auto2(0, nullptr, nullptr);
}


struct nc_file {
    int id = -1;
    ~nc_file() {
        if (id >= 0) netcdf().nc_close(id);
    }
};

std::optional<scalar_type> type_of(nc_type t) {
    switch (t) {
        case NC_BYTE: return scalar_type::i8;
        case NC_UBYTE: return scalar_type::u8;
        case NC_SHORT: return scalar_type::i16;
        case NC_USHORT: return scalar_type::u16;
        case NC_INT: return scalar_type::i32;
        case NC_UINT: return scalar_type::u32;
        case NC_FLOAT: return scalar_type::f32;
        case NC_DOUBLE: return scalar_type::f64;
        default: return std::nullopt;
    }
}

std::string dim_name(int nc, int dim) {
    char n[NC_MAX_NAME + 1] = {};
    netcdf().nc_inq_dimname(nc, dim, n);
    return n;
}

std::string text_attribute(int nc, int var, const char* att) {
    nc_type t;
    size_t len = 0;
    if (netcdf().nc_inq_att(nc, var, att, &t, &len) != NC_NOERR || t != NC_CHAR || len > 4096) return {};
    std::string s(len, '\0');
    if (netcdf().nc_get_att_text(nc, var, att, s.data()) != NC_NOERR) return {};
    while (!s.empty() && s.back() == '\0') s.pop_back();
    return s;
}

std::optional<std::vector<double>> number_attribute(int nc, int var, const char* att, std::size_t n) {
    nc_type t;
    size_t len = 0;
    if (netcdf().nc_inq_att(nc, var, att, &t, &len) != NC_NOERR || len != n || t == NC_CHAR || t == NC_STRING) return std::nullopt;
    std::vector<double> v(n);
    if (netcdf().nc_get_att_double(nc, var, att, v.data()) != NC_NOERR) return std::nullopt;
    return v;
}

// A 1-D coordinate variable of dimension `dim` (the variable named like it), as doubles.
std::optional<std::vector<double>> coordinate(int nc, int dim) {
    int var = -1, nd = 0, d0 = -1;
    if (netcdf().nc_inq_varid(nc, dim_name(nc, dim).c_str(), &var) != NC_NOERR) return std::nullopt;
    if (netcdf().nc_inq_varndims(nc, var, &nd) != NC_NOERR || nd != 1) return std::nullopt;
    netcdf().nc_inq_vardimid(nc, var, &d0);
    if (d0 != dim) return std::nullopt;
    size_t len = 0;
    netcdf().nc_inq_dimlen(nc, dim, &len);
    std::vector<double> v(len);
    if (len == 0 || netcdf().nc_get_var_double(nc, var, v.data()) != NC_NOERR) return std::nullopt;
    return v;
}

// The step of evenly spaced coordinates, or nothing. Doubles: each difference within 1e-6 of the
// first (the step). Values stored in a narrower type (float32, as most codes write x = i * dx,
// or integers) carry its rounding: each value within 4 units in the last place of the largest
// of the line through the first and last, whose slope is the step.
std::optional<double> even_step(const std::vector<double>& c, bool narrow) {
    if (!narrow) {
        const double step = c[1] - c[0];
        bool even = step != 0 && std::isfinite(step);
        for (std::size_t i = 2; even && i < c.size(); ++i) even = std::abs((c[i] - c[i - 1]) - step) <= 1e-6 * std::abs(step);
        if (!even) return std::nullopt;
        return step;
    }
    const double n = static_cast<double>(c.size() - 1);
    const double step = (c.back() - c.front()) / n;
    if (!(step != 0) || !std::isfinite(step)) return std::nullopt;
    const double largest = std::max(std::abs(c.front()), std::abs(c.back()));
    const double tol = 1e-6 * std::abs(step) + 4 * static_cast<double>(std::numeric_limits<float>::epsilon()) * largest;
    for (std::size_t i = 0; i < c.size(); ++i)
        if (!(std::abs(c[i] - (c.front() + static_cast<double>(i) * step)) <= tol)) return std::nullopt;
    return step;
}

// Is the first of a 4-D variable's dimensions time: unlimited, or named / marked as time?
bool time_dimension(int nc, int dim) {
    int unlimited[NC_MAX_DIMS];
    int nu = 0;
    if (netcdf().nc_inq_unlimdims(nc, &nu, unlimited) == NC_NOERR)
        for (int i = 0; i < nu; ++i)
            if (unlimited[i] == dim) return true;
    const std::string n = dim_name(nc, dim);
    if (n == "time" || n == "t" || n == "Time") return true;
    int var = -1;
    if (netcdf().nc_inq_varid(nc, n.c_str(), &var) == NC_NOERR) {
        if (text_attribute(nc, var, "axis") == "T" || text_attribute(nc, var, "standard_name") == "time") return true;
        if (text_attribute(nc, var, "units").find(" since ") != std::string::npos) return true;
    }
    return false;
}

struct candidate {
    std::string name;
    std::string shape;
};

}  // namespace

std::vector<described> describe_netcdf(const fs::path& path, const raw_options& opt) {
    library_for(path, netcdf);
    quiet_hdf5();
    const std::string name = path.string();
    const std::uint64_t size = file_size_of(path);
    nc_file nc;
    if (const int rc = netcdf().nc_open(path.c_str(), NC_NOWRITE, &nc.id); rc != NC_NOERR)
        throw error(name + ": libnetcdf cannot open it: " + netcdf().nc_strerror(rc));
    int nvars = 0;
    netcdf().nc_inq_nvars(nc.id, &nvars);
    std::vector<candidate> found;
    std::vector<array_entry> arrays;
    for (int v = 0; v < nvars; ++v) {
        char vn[NC_MAX_NAME + 1] = {};
        int nd = 0;
        nc_type t;
        netcdf().nc_inq_var(nc.id, v, vn, &t, &nd, nullptr, nullptr);
        if (!type_of(t) || (nd != 3 && nd != 4)) continue;
        int dims[NC_MAX_VAR_DIMS];
        netcdf().nc_inq_vardimid(nc.id, v, dims);
        if (nd == 4 && !time_dimension(nc.id, dims[0])) continue;
        std::string shape;
        for (int i = 0; i < nd; ++i) {
            size_t len = 0;
            netcdf().nc_inq_dimlen(nc.id, dims[i], &len);
            shape += (i ? "," : "") + dim_name(nc.id, dims[i]) + "=" + std::to_string(len);
        }
        found.push_back({vn, shape});
        static const char* const names[] = {"", "byte", "char", "short", "int", "float", "double", "ubyte", "ushort", "uint"};
        arrays.push_back({vn, t >= 1 && t <= 9 ? names[t] : std::to_string(t), 1, text_attribute(nc.id, v, "units"), shape, true});
    }
    auto listing = [&] {
        if (found.empty()) return std::string("it has no 3-D variable, nor a 4-D one with time first");
        std::string s = "variables that fit: ";
        for (std::size_t i = 0; i < found.size(); ++i) s += (i ? ", " : "") + found[i].name + "(" + found[i].shape + ")";
        return s;
    };
    const variable_spec spec = parse_variable(opt.variable);
    std::string want = spec.name;
    if (want.empty()) {
        if (found.size() != 1 && !(opt.first_of_several && !found.empty()))
            throw error(name + ": give the variable with --var NAME (" + listing() + ")");
        want = found.front().name;
    }
    if (std::none_of(found.begin(), found.end(), [&](const candidate& c) { return c.name == want; }))
        throw error(name + ": no variable '" + want + "' of 3 dimensions, or 4 with time first (" + listing() + ")");
    int var = -1, nd = 0;
    nc_type t;
    netcdf().nc_inq_varid(nc.id, want.c_str(), &var);
    netcdf().nc_inq_var(nc.id, var, nullptr, &t, &nd, nullptr, nullptr);
    int dims[NC_MAX_VAR_DIMS];
    netcdf().nc_inq_vardimid(nc.id, var, dims);
    size_t len[4] = {1, 1, 1, 1};
    for (int i = 0; i < nd; ++i) netcdf().nc_inq_dimlen(nc.id, dims[i], &len[i]);
    const int o = nd == 4 ? 1 : 0;  // C order: (time,) z, y, x
    described d;
    d.format = "NetCDF";
    int fmt = 0;
    if (netcdf().nc_inq_format(nc.id, &fmt) == NC_NOERR)
        d.format = fmt == NC_FORMAT_NETCDF4 || fmt == NC_FORMAT_NETCDF4_CLASSIC ? "NetCDF-4" : "NetCDF classic";
    d.variable = want;
    d.arrays = std::move(arrays);
    for (int i = o; i < nd; ++i)
        if (len[i] < 1 || len[i] > (size_t{1} << 31)) throw error(name + ": " + want + " has an empty or too large dimension");
    d.dims = {static_cast<std::int64_t>(len[o + 2]), static_cast<std::int64_t>(len[o + 1]), static_cast<std::int64_t>(len[o])};
    const std::string where = name + ": variable '" + want + "'";
    choose_component(d, *type_of(t), 1, spec, where);
    apply_cf_attributes(d, [&](const char* a, std::size_t n) { return number_attribute(nc.id, var, a, n); }, where);
    d.units = text_attribute(nc.id, var, "units");
    // Each size is at most 2^31, but their product is not: 2^31 x 2^31 x 4 wrapped to 0.
    checked_step_bytes(d.dims, scalar_size(d.file.stored), where);
    // Spacing and origin from the coordinate variables of x, y, z (else 1 and 0), which must be
    // evenly spaced: tvvr renders uniform grids, and an uneven (rectilinear) axis drawn with
    // spacing 1 was a wrong picture with exit 0.
    for (int a = 0; a < 3; ++a) {
        const int dim = dims[o + 2 - a];
        const auto c = coordinate(nc.id, dim);
        if (!c || c->size() < 2) continue;
        int cv = -1;
        nc_type ct = NC_DOUBLE;
        netcdf().nc_inq_varid(nc.id, dim_name(nc.id, dim).c_str(), &cv);
        netcdf().nc_inq_vartype(nc.id, cv, &ct);
        const auto step = even_step(*c, ct != NC_DOUBLE);
        if (!step)
            throw error(name + ": coordinate variable '" + dim_name(nc.id, dim) +
                        "' is not evenly spaced (a rectilinear axis; tvvr renders uniform grids)");
        d.spacing[static_cast<std::size_t>(a)] = std::abs(*step);
        d.origin[static_cast<std::size_t>(a)] = std::min((*c)[0], c->back());
    }
    // The range: actual_range (CF), else valid_range, when the values are not packed and the
    // attribute is finite and ordered (actual_range [5, 1] or valid_range [nan, inf] would map
    // the data off the colour map); else the values are scanned.
    const bool packed = number_attribute(nc.id, var, "scale_factor", 1) || number_attribute(nc.id, var, "add_offset", 1);
    std::optional<value_range> range;
    if (!packed) {
        range = ordered_range(number_attribute(nc.id, var, "actual_range", 2));
        if (!range) range = ordered_range(number_attribute(nc.id, var, "valid_range", 2));
    }
    // Times: the time coordinate's values (4-D), or a one-value `time` variable (3-D per file).
    const std::int64_t steps =
        nd == 4 ? checked_step_count(static_cast<std::int64_t>(std::min<size_t>(len[0], size_t{1} << 62)), where) : 1;
    std::vector<std::optional<double>> times(static_cast<std::size_t>(steps));
    int time_var = -1;
    if (nd == 4) {
        if (auto c = coordinate(nc.id, dims[0]); c && c->size() == static_cast<std::size_t>(steps))
            for (std::size_t i = 0; i < c->size(); ++i) times[i] = (*c)[i];
        netcdf().nc_inq_varid(nc.id, dim_name(nc.id, dims[0]).c_str(), &time_var);
    } else if (netcdf().nc_inq_varid(nc.id, "time", &time_var) == NC_NOERR) {
        int tnd = 0;
        netcdf().nc_inq_varndims(nc.id, time_var, &tnd);
        size_t n = 1;
        if (tnd == 1) {
            int td = 0;
            netcdf().nc_inq_vardimid(nc.id, time_var, &td);
            netcdf().nc_inq_dimlen(nc.id, td, &n);
        }
        double v = 0;
        if (tnd <= 1 && n == 1 && netcdf().nc_get_var_double(nc.id, time_var, &v) == NC_NOERR) times[0] = v;
    }
    if (time_var >= 0) d.time_units = text_attribute(nc.id, time_var, "units");
    std::vector<described> out;
    for (std::int64_t s = 0; s < steps; ++s) {
        described e = d;
        step_file& f = e.file;
        f.source = f.data = path;
        f.enc = netcdf_variable{{want, nd == 4 ? s : -1}};
        f.offset = 0;
        f.length = size;
        f.time = times[static_cast<std::size_t>(s)];
        f.header_range = range;
        out.push_back(std::move(e));
    }
    return out;
}

std::vector<std::byte> netcdf_variable::decode(std::vector<std::byte> bytes, const step_file& f, std::uint64_t out_bytes) const {
    library_for(f.data, netcdf);
    quiet_hdf5();  // the host thread, not the one that opened the file
    const std::string where = f.data.string() + ": variable '" + variable + "'";
    nc_file nc;
    // libnetcdf reads the buffer in place (NC_NOWRITE: it neither changes nor frees it).
    if (const int rc = netcdf().nc_open_mem(f.data.c_str(), NC_NOWRITE, bytes.size(), const_cast<std::byte*>(bytes.data()), &nc.id);
        rc != NC_NOERR)
        throw error(f.data.string() + ": libnetcdf cannot open the bytes read: " + netcdf().nc_strerror(rc));
    int var = -1, nd = 0;
    if (netcdf().nc_inq_varid(nc.id, variable.c_str(), &var) != NC_NOERR || netcdf().nc_inq_varndims(nc.id, var, &nd) != NC_NOERR)
        throw error(where + ": gone (the file changed since it was opened)");
    int dims[NC_MAX_VAR_DIMS];
    netcdf().nc_inq_vardimid(nc.id, var, dims);
    size_t start[4] = {0, 0, 0, 0}, count[4] = {1, 1, 1, 1};
    std::uint64_t n = 1;
    for (int i = 0; i < nd && i < 4; ++i) {
        netcdf().nc_inq_dimlen(nc.id, dims[i], &count[i]);
        if (time_index >= 0 && i == 0) {
            start[0] = static_cast<size_t>(time_index);
            count[0] = 1;
        }
        n *= count[i];
    }
    if (nd > 4 || n * scalar_size(f.stored) != out_bytes) throw error(where + ": changed shape since it was opened");
    std::vector<std::byte> out(out_bytes);
    // nc_get_vara converts from the file's type and byte order to the native one.
    int rc = NC_NOERR;
    switch (f.stored) {
        case scalar_type::i8: rc = netcdf().nc_get_vara_schar(nc.id, var, start, count, reinterpret_cast<signed char*>(out.data())); break;
        case scalar_type::u8: rc = netcdf().nc_get_vara_uchar(nc.id, var, start, count, reinterpret_cast<unsigned char*>(out.data())); break;
        case scalar_type::i16: rc = netcdf().nc_get_vara_short(nc.id, var, start, count, reinterpret_cast<short*>(out.data())); break;
        case scalar_type::u16: rc = netcdf().nc_get_vara_ushort(nc.id, var, start, count, reinterpret_cast<unsigned short*>(out.data())); break;
        case scalar_type::i32: rc = netcdf().nc_get_vara_int(nc.id, var, start, count, reinterpret_cast<int*>(out.data())); break;
        case scalar_type::u32: rc = netcdf().nc_get_vara_uint(nc.id, var, start, count, reinterpret_cast<unsigned int*>(out.data())); break;
        case scalar_type::f32: rc = netcdf().nc_get_vara_float(nc.id, var, start, count, reinterpret_cast<float*>(out.data())); break;
        case scalar_type::f64: rc = netcdf().nc_get_vara_double(nc.id, var, start, count, reinterpret_cast<double*>(out.data())); break;
    }
    if (rc != NC_NOERR) throw error(where + ": libnetcdf cannot read step " + std::to_string(time_index) + ": " + netcdf().nc_strerror(rc));
    return out;
}

}  // namespace tvvr
