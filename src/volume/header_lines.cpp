// The shared header rules (header_lines.hpp): lines, byte-order marks, keys given twice,
// checked numbers, a step's checked size.
#include "volume/header_lines.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <fstream>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/regular_file.hpp"

namespace tvvr {
namespace {

std::string shown(std::string_view token) {
    return std::string(token.substr(0, 40)) + (token.size() > 40 ? "..." : "");
}

}  // namespace

header_lines::header_lines(std::string_view text, std::string name, std::string what)
    : text_(text), in_memory_(true), size_(text.size()), name_(std::move(name)), what_(std::move(what)) {
    check_bom();
}

header_lines::header_lines(read_fn read, std::uint64_t size, std::string name, std::string what)
    : read_(std::move(read)), size_(size), name_(std::move(name)), what_(std::move(what)) {
    check_bom();
}

void header_lines::check_bom() {
    std::string head;
    if (in_memory_) {
        head = std::string(text_.substr(0, 3));
    } else {
        const auto b = read_(0, 3);
        head.assign(reinterpret_cast<const char*>(b.data()), b.size());
    }
    const auto starts = [&](std::string_view m) { return head.compare(0, m.size(), m) == 0 && head.size() >= m.size(); };
    if (starts("\xEF\xBB\xBF"))
        throw error(name_ + ": starts with a UTF-8 byte-order mark (EF BB BF), invisible in most editors; " + what_ +
                    " is plain ASCII: save it without the mark");
    for (const char* m : {"\xFF\xFE", "\xFE\xFF"})
        if (starts(m))
            throw error(name_ + ": starts with a UTF-16 byte-order mark (" + (m[0] == '\xFF' ? "FF FE" : "FE FF") +
                        "): the file is UTF-16 text; " + what_ + " is plain ASCII: save it as ASCII");
}

std::optional<header_line> header_lines::next() {
    if (pos_ >= size_) return std::nullopt;
    auto too_long = [&] {
        return error(name_ + ": the header is longer than the limit of " + std::to_string(max_header_bytes) + " bytes");
    };
    header_line l;
    l.begin = pos_;
    bool newline = false;
    if (in_memory_) {
        const char* start = text_.data() + pos_;
        const auto* nl = static_cast<const char*>(std::memchr(start, '\n', size_ - pos_));
        const std::uint64_t take = nl ? static_cast<std::uint64_t>(nl - start) : size_ - pos_;
        if (header_bytes_ + take + (nl ? 1 : 0) > max_header_bytes) throw too_long();
        l.text.assign(start, take);
        newline = nl != nullptr;
    } else {
        // In chunks, so that a long line is refused after max_header_bytes, not read whole.
        std::uint64_t at = pos_;
        while (at < size_) {
            const auto chunk = read_(at, 4096);
            if (chunk.empty()) break;
            const auto* c = reinterpret_cast<const char*>(chunk.data());
            const auto* nl = static_cast<const char*>(std::memchr(c, '\n', chunk.size()));
            const std::size_t take = nl ? static_cast<std::size_t>(nl - c) : chunk.size();
            l.text.append(c, take);
            at += take;
            if (header_bytes_ + l.text.size() + (nl ? 1 : 0) > max_header_bytes) throw too_long();
            if (nl) {
                newline = true;
                break;
            }
        }
    }
    l.end = pos_ + l.text.size() + (newline ? 1 : 0);
    if (!newline && l.end < size_) l.end = size_;  // the read ended early: the rest is not there
    header_bytes_ += l.end - l.begin;
    pos_ = l.end;
    l.number = ++line_no_;
    while (!l.text.empty() && (l.text.back() == '\r' || l.text.back() == ' ' || l.text.back() == '\t')) l.text.pop_back();
    return l;
}

std::optional<header_line> header_lines::next_nonblank() {
    while (auto l = next())
        if (!trim_blanks(l->text).empty()) return l;
    return std::nullopt;
}

void header_lines::seek(std::uint64_t pos, int lines) {
    pos_ = std::min(pos, size_);
    line_no_ += lines;
}

void header_lines::fail(const std::string& what) const {
    throw error(name_ + ": line " + std::to_string(line_no_) + ": " + what);
}

void once_keys::once(const std::string& key, int line, const std::string& where) {
    const auto [it, fresh] = first_.emplace(key, line);
    if (!fresh)
        throw error(where + ": given twice (lines " + std::to_string(it->second) + " and " + std::to_string(line) +
                    "); it may appear once");
}

std::string_view trim_blanks(std::string_view s) {
    auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
    while (!s.empty() && blank(s.front())) s.remove_prefix(1);
    while (!s.empty() && blank(s.back())) s.remove_suffix(1);
    return s;
}

std::vector<std::string_view> header_words(std::string_view s) {
    std::vector<std::string_view> w;
    std::size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
        std::size_t j = i;
        while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
        if (j > i) w.push_back(s.substr(i, j - i));
        i = j;
    }
    return w;
}

std::string ascii_lower(std::string_view s) {
    std::string r(s);
    for (char& c : r)
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    return r;
}

std::string ascii_upper(std::string_view s) {
    std::string r(s);
    for (char& c : r)
        if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
    return r;
}

std::int64_t header_integer(std::string_view token, const std::string& where) {
    std::int64_t v = 0;
    const auto [p, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
    if (ec == std::errc::result_out_of_range && p == token.data() + token.size())
        throw error(where + ": '" + shown(token) + "' is out of range (64-bit integers)");
    if (token.empty() || ec != std::errc{} || p != token.data() + token.size())
        throw error(where + ": expected an integer, got '" + shown(token) + "'");
    return v;
}

std::int64_t header_integer(std::string_view token, std::int64_t lo, std::int64_t hi, const std::string& where) {
    const std::int64_t v = header_integer(token, where);
    if (v < lo || v > hi)
        throw error(where + ": must be " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + std::to_string(v));
    return v;
}

double header_number(std::string_view token, const std::string& where) {
    double v = 0;
    const auto [p, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
    if (ec == std::errc::result_out_of_range && p == token.data() + token.size())
        throw error(where + ": '" + shown(token) + "' is out of range (double precision)");
    if (token.empty() || ec != std::errc{} || p != token.data() + token.size())
        throw error(where + ": expected a number, got '" + shown(token) + "'");
    return v;
}

std::uint64_t checked_step_bytes(dims3 d, std::uint64_t element_bytes, const std::string& where) {
    if (d.x < 1 || d.y < 1 || d.z < 1 || element_bytes < 1) throw error(where + ": every size must be at least 1");
    auto n = checked_mul(static_cast<std::uint64_t>(d.x), static_cast<std::uint64_t>(d.y));
    if (n) n = checked_mul(*n, static_cast<std::uint64_t>(d.z));
    if (n) n = checked_mul(*n, element_bytes);
    if (!n) throw error(where + ": the voxel count overflows 64 bits");
    if (*n > max_step_bytes)
        throw error(where + ": asks for " + std::to_string(*n) + " bytes per step, more than the limit of " +
                    std::to_string(max_step_bytes));
    return *n;
}

std::string read_header_text(const std::filesystem::path& path, const std::string& expected, bool blank_line_ends) {
    require_regular_file(path, expected);  // a FIFO would block the open below forever
    std::ifstream in(path, std::ios::binary);
    if (!in) throw error(path.string() + ": cannot open");
    std::string text;
    char buf[4096];
    bool blank = false;
    while (!blank && text.size() <= max_header_bytes && in) {
        in.read(buf, sizeof buf);
        const std::size_t from = text.size() < 2 ? 0 : text.size() - 2;
        text.append(buf, static_cast<std::size_t>(in.gcount()));
        blank = blank_line_ends &&
                (text.find("\n\n", from) != std::string::npos || text.find("\n\r\n", from) != std::string::npos);
    }
    // A failed read (EIO from /proc/self/mem, a bad disk) is not an empty header.
    if (in.bad()) throw error(path.string() + ": cannot read");
    return text;
}

}  // namespace tvvr
