// Aligned, owning byte buffers: what O_DIRECT and registered io_uring buffers need.
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <span>

#include "common/huge_pages.hpp"

namespace tvvr::io {

inline constexpr std::size_t direct_alignment = 4096;

// Buffers of this size and more are mappings of their own (common/huge_pages.hpp), not heap:
// freed, they go back to the kernel or to the mapping cache whole. From the heap, a step's
// buffers of a few hundred KB (the brick cuts of a 64^3 step) allocated on one thread and freed
// on another fragmented glibc's arenas, whose footprint then grew with the series for a few
// dozen steps (64^3 floats, P = 1: 16 MB resident for 4 steps, 34 MB for 28, 37 MB for 100,
// where the heap's live peak was 6 MB).
inline constexpr std::size_t mapped_buffer_bytes = std::size_t{256} << 10;

namespace detail {
struct aligned_delete {
    std::size_t alignment = direct_alignment;
    std::size_t mapped = 0;  // bytes of a huge-page mapping, 0 for the heap
    void operator()(std::byte* p) const {
        if (mapped != 0)
            unmap_huge_reused(p, mapped);
        else
            ::operator delete(p, std::align_val_t{alignment});
    }
};
}  // namespace detail

// A buffer whose start is aligned to `alignment` and whose capacity is a multiple of it: from the
// heap, or from 2 MiB huge pages for 2 MiB and more (common/huge_pages.hpp: a step's buffers
// otherwise cost a page fault per 4 KiB). Move-only. size() is the part in use (set by resize, at
// most capacity()); the bytes are not initialised. Owned by whoever holds it; it may be moved to
// another thread with its payload.
class aligned_buffer {
public:
    aligned_buffer() = default;
    explicit aligned_buffer(std::size_t size, std::size_t alignment = direct_alignment)
        : capacity_((size + alignment - 1) / alignment * alignment), size_(size) {
        if (capacity_ == 0) capacity_ = alignment;
        if (capacity_ >= mapped_buffer_bytes && alignment <= huge_page_bytes) {
            capacity_ = round_up_small(capacity_);
            data_.reset(static_cast<std::byte*>(map_huge_reused(capacity_)));
            data_.get_deleter().mapped = capacity_;
        } else {
            data_.reset(static_cast<std::byte*>(::operator new(capacity_, std::align_val_t{alignment})));
        }
        data_.get_deleter().alignment = alignment;
    }
    std::byte* data() { return data_.get(); }
    const std::byte* data() const { return data_.get(); }
    std::size_t size() const { return size_; }
    std::size_t capacity() const { return capacity_; }
    bool empty() const { return size_ == 0; }
    // Changes the size in use; n must not exceed capacity().
    void resize(std::size_t n) { size_ = n <= capacity_ ? n : capacity_; }
    std::span<std::byte> span() { return {data_.get(), size_}; }
    std::span<const std::byte> span() const { return {data_.get(), size_}; }
    explicit operator bool() const { return data_ != nullptr; }

private:
    std::unique_ptr<std::byte, detail::aligned_delete> data_;
    std::size_t capacity_ = 0, size_ = 0;
};

}  // namespace tvvr::io
