// Libraries loaded on first use with dlopen instead of linked: FFmpeg's for a movie
// (output/movie.cpp), NetCDF's and HDF5's for a file of theirs (volume/netcdf.cpp,
// volume/hdf5.cpp), so that a run which needs none of them does not map and bind them and what
// they bring at start-up. Debian builds every library with BIND_NOW, so each one linked costs
// every process its symbol lookups: FFmpeg's codecs were 134 of 157 libraries (session 5);
// NetCDF and HDF5 with the 34 they bring (curl, GnuTLS, Kerberos, LDAP, ICU...) 37 of 55, and
// `tvvr --version` took 21.8 ms with them linked, 10.2 ms without (docs/benchmarks.md).
#pragma once

#include <dlfcn.h>

#include <filesystem>
#include <string>

#include "common/error.hpp"

namespace tvvr {

// One library, by soname (dlopen keeps one copy a process, however often it is opened, and it
// stays loaded: the tables of functions taken from it live as long as the process). `purpose`
// begins the errors: "cannot read NetCDF files: libnetcdf.so.19 did not load: <dlerror>".
class shared_library {
public:
    shared_library(const char* soname, std::string purpose)
        : soname_(soname), purpose_(std::move(purpose)), handle_(::dlopen(soname, RTLD_NOW | RTLD_LOCAL)) {
        if (handle_ == nullptr) throw error(purpose_ + ": " + soname_ + " did not load: " + ::dlerror());
    }
    // `name` into `out` (a function pointer, or a pointer to a variable of the library).
    template <class T>
    void load(const char* name, T& out) const {
        void* p = ::dlsym(handle_, name);
        if (p == nullptr) throw error(purpose_ + ": " + soname_ + " has no " + name);
        out = reinterpret_cast<T>(p);
    }

private:
    const char* soname_;
    std::string purpose_;
    void* handle_;
};

// Calls `get` (a getter of a library's table, which loads it the first time); where the library
// does not load, the error names `file`, the file that needed it, first.
template <class F>
decltype(auto) library_for(const std::filesystem::path& file, F&& get) {
    try {
        return get();
    } catch (const error& e) {
        throw error(file.string() + ": " + e.what());
    }
}

}  // namespace tvvr
