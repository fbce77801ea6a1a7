// Libraries loaded on first use with dlopen instead of linked: NetCDF's and HDF5's for a file of
// theirs (volume/netcdf.cpp, volume/hdf5.cpp), so that a run which reads neither does not map and
// bind them and the 34 libraries they bring (curl, GnuTLS, Kerberos, LDAP, ICU...) at start-up.
// Debian builds every library with BIND_NOW, so each one linked costs every process its symbol
// lookups: `tvvr --version` took 21 ms with them linked, 10 ms without (docs/benchmarks.md).
// The sonames come from the build's linker cache (src/volume/meson.build).
#pragma once

#include <dlfcn.h>

#include <string>

#include "common/error.hpp"

namespace tvvr {

// The library `soname` (dlopen keeps one copy a process, however often it is opened); `purpose`
// begins the error: "cannot read NetCDF files: libnetcdf.so.19 did not load: ...".
inline void* load_library(const char* soname, const std::string& purpose) {
    void* h = ::dlopen(soname, RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) throw error(purpose + ": " + soname + " did not load: " + ::dlerror());
    return h;
}

// `name` from library `h` into `out` (a function pointer, or a pointer to a variable).
template <class T>
void load_symbol(void* h, const char* soname, const char* name, T& out, const std::string& purpose) {
    void* p = ::dlsym(h, name);
    if (p == nullptr) throw error(purpose + ": " + soname + " has no " + name);
    out = reinterpret_cast<T>(p);
}

}  // namespace tvvr
