// The text built in a string stream, or std::bad_alloc when building it ran out of memory.
//
// iostreams swallow the exceptions of their insertions: a std::bad_alloc inside `s << x` only sets
// badbit, and s.str() then hands on a truncated text as if it were whole. The allocation-failure
// sweeps of session 10 found an EXR frame written with its tvvr.camera attribute cut off
// ("azimuth=35 elev"); a metrics CSV, a calibration cache or a model CSV could be cut the same
// way. Every text tvvr writes or parses from a string stream goes through here.
#pragma once

#include <new>
#include <sstream>
#include <string>

namespace tvvr {

template <class Stream>
std::string text_of(const Stream& s) {
    if (s.bad()) throw std::bad_alloc();
    return s.str();
}

}  // namespace tvvr
