// Aligned, owning byte buffers: what O_DIRECT and registered io_uring buffers need.
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <span>

#include "common/huge_pages.hpp"

namespace tvvr::io {

inline constexpr std::size_t direct_alignment = 4096;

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
        if (capacity_ >= huge_page_bytes && alignment <= huge_page_bytes) {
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
