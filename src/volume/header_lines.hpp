// The rules every text header shares (NRRD, VisIt BOV, legacy VTK): one line reader and one set
// of checked number parsers, so that each format refuses the same things with the same words.
//
//  - A header is at most max_header_bytes (1 MiB) of lines; one longer is refused ("the header is
//    longer than the limit of 1048576 bytes"), never cut: fields past a cut would be lost.
//  - A byte-order mark at the start (UTF-8 EF BB BF, UTF-16 FF FE / FE FF) is named: it is
//    invisible in an editor and would otherwise give "not a ... file" or an unknown first key.
//  - A line ends at LF; CR, spaces and tabs before it are dropped (CRLF files read as LF files).
//  - A key given twice is refused naming both lines (as teem refuses a NRRD field given twice).
//  - Integers are whole tokens: no trailing junk, no wrap, no value outside 64 bits; sizes and
//    offsets are checked by the caller's range, and a step's byte count is overflow-checked.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "volume/box.hpp"

namespace tvvr {

// No step may ask for more than this many bytes of voxels; a header that does is refused
// before anything is allocated (a corrupt or hostile size must not exhaust memory).
inline constexpr std::uint64_t max_step_bytes = std::uint64_t{64} << 30;

// The longest header text any format's reader takes (its lines, the data between them not
// counted); a longer one is an error.
inline constexpr std::size_t max_header_bytes = std::size_t{1} << 20;

struct header_line {
    std::string text;         // without its LF and the CR, spaces and tabs before it
    int number = 0;           // from 1
    std::uint64_t begin = 0;  // offset of its first byte
    std::uint64_t end = 0;    // offset just past its LF (or the end of the input)
};

// Lines of a header, read one at a time from a text in memory or from a file through `read`
// (which may hold binary data between the lines, as legacy VTK does: seek() steps over them).
class header_lines {
public:
    // read(offset, n): up to n bytes at offset (fewer at the end).
    using read_fn = std::function<std::vector<std::byte>(std::uint64_t, std::uint64_t)>;

    // `what` names the header in messages ("a NRRD header"). Both throw tvvr::error naming
    // `name` when the input starts with a byte-order mark.
    header_lines(std::string_view text, std::string name, std::string what);
    header_lines(read_fn read, std::uint64_t size, std::string name, std::string what);

    // The next line, or nothing at the end of the input. Throws when the lines read so far
    // pass max_header_bytes.
    std::optional<header_line> next();
    // The next line that is not empty.
    std::optional<header_line> next_nonblank();

    std::uint64_t pos() const { return pos_; }
    std::uint64_t size() const { return size_; }
    int line_no() const { return line_no_; }
    const std::string& name() const { return name_; }
    // Moves past data that are not header lines (`lines` of them counted in the line numbers).
    void seek(std::uint64_t pos, int lines = 0);
    // "NAME: line N: what" for the last line read.
    [[noreturn]] void fail(const std::string& what) const;

private:
    void check_bom();
    read_fn read_;
    std::string_view text_;
    bool in_memory_ = false;
    std::uint64_t size_ = 0;
    std::string name_, what_;
    std::uint64_t pos_ = 0;
    std::uint64_t header_bytes_ = 0;  // of the lines read
    int line_no_ = 0;
    std::string buf_;             // bytes read from `read_` starting at buf_start_
    std::uint64_t buf_start_ = 0;
};

// A key that may appear once: once() throws "WHERE: given twice (lines A and B); it may appear
// once" when `key` was seen before. `key` is the canonical spelling (NRRD: no spaces, lower case).
class once_keys {
public:
    void once(const std::string& key, int line, const std::string& where);

private:
    std::map<std::string, int> first_;
};

// Text helpers every header uses.
std::string_view trim_blanks(std::string_view s);  // spaces, tabs and CRs at both ends
std::vector<std::string_view> header_words(std::string_view s);  // split on spaces and tabs
std::string ascii_lower(std::string_view s);
std::string ascii_upper(std::string_view s);

// `token` as a whole 64-bit integer; throws "WHERE: expected an integer, got 'x'" or
// "WHERE: 'x' is out of range (64-bit integers)".
std::int64_t header_integer(std::string_view token, const std::string& where);
// header_integer, and at least `lo` and at most `hi`: "WHERE: must be LO..HI, got V".
std::int64_t header_integer(std::string_view token, std::int64_t lo, std::int64_t hi, const std::string& where);
// `token` as a whole number (from_chars: "nan", "inf" included); "WHERE: expected a number,
// got 'x'"; a magnitude past the double range is "out of range".
double header_number(std::string_view token, const std::string& where);

// The bytes of one step: x * y * z * element_bytes, each size at least 1. Throws "WHERE: the
// voxel count overflows 64 bits" or "WHERE: asks for N bytes per step, more than the limit of
// M" (max_step_bytes). Every reader computes a step's size through it.
std::uint64_t checked_step_bytes(dims3 d, std::uint64_t element_bytes, const std::string& where);

// The first bytes of `path` that a header can take: all of it up to max_header_bytes + 1 (one
// more than the limit, so a longer header is seen to be longer), or, with `blank_line_ends`, up
// to the first blank line when that comes first (an attached NRRD's data follow it). Refuses a
// directory, FIFO or device (`expected` names what the file should be) and a failed read.
std::string read_header_text(const std::filesystem::path& path, const std::string& expected, bool blank_line_ends);

}  // namespace tvvr
