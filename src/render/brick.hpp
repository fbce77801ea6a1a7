// A brick after the init stage: voxel words (gradient and quantized value) and macro cells, ready
// to ray-cast.
#pragma once

#if defined(__F16C__)
#include <immintrin.h>
#endif
#include <cmath>
#include <cstring>
#include <limits>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <span>
#include <utility>
#include <vector>

#include "common/huge_pages.hpp"
#include "common/value_range.hpp"
#include "render/value_scale.hpp"
#include "volume/box.hpp"
#include "volume/scalar.hpp"

namespace tvvr::render {

// Four half floats (IEEE binary16, kept as their bits), converted in one instruction (F16C)
// when the ray caster interpolates gradients: 8 bytes per voxel instead of 12 or 16. Bits, not
// _Float16: clang 14, which tvvr builds with, has no _Float16 on x86.
using half4 = std::uint16_t __attribute__((vector_size(8)));
using float4v = float __attribute__((vector_size(16)));

#if defined(__F16C__)
inline half4 to_half4(float a, float b, float c, float d) {
    const __m128i h = _mm_cvtps_ph(_mm_set_ps(d, c, b, a), _MM_FROUND_TO_NEAREST_INT);
    half4 r;
    std::memcpy(&r, &h, sizeof r);
    return r;
}
inline float4v from_half4(half4 h) {
    __m128i v = _mm_setzero_si128();
    std::memcpy(&v, &h, sizeof h);
    const __m128 f = _mm_cvtph_ps(v);
    float4v r;
    std::memcpy(&r, &f, sizeof r);
    return r;
}
#else
// Without F16C (-Dnative=false on an old CPU): the same conversions in scalar code.
inline std::uint16_t float_to_half_bits(float f) {
    std::uint32_t x;
    std::memcpy(&x, &f, 4);
    const std::uint32_t sign = (x >> 16) & 0x8000u;
    const int exp = static_cast<int>((x >> 23) & 0xff) - 127 + 15;
    std::uint32_t mant = x & 0x7fffffu;
    if (((x >> 23) & 0xff) == 0xff) return static_cast<std::uint16_t>(sign | 0x7c00u | (mant ? 0x200u : 0u));
    if (exp >= 31) return static_cast<std::uint16_t>(sign | 0x7c00u);
    if (exp <= 0) {
        if (exp < -10) return static_cast<std::uint16_t>(sign);
        mant |= 0x800000u;
        const int shift = 14 - exp;
        std::uint32_t h = mant >> shift;
        if ((mant >> (shift - 1)) & 1u) h += 1;  // round half up (close enough for gradients)
        return static_cast<std::uint16_t>(sign | h);
    }
    std::uint32_t h = sign | (static_cast<std::uint32_t>(exp) << 10) | (mant >> 13);
    if (mant & 0x1000u) h += 1;
    return static_cast<std::uint16_t>(h);
}
inline float half_bits_to_float(std::uint16_t h) {
    const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000u) << 16;
    const std::uint32_t exp = (h >> 10) & 0x1fu, mant = h & 0x3ffu;
    std::uint32_t x;
    if (exp == 0) {
        if (mant == 0) {
            x = sign;
        } else {
            float f = std::ldexp(static_cast<float>(mant), -24);
            return sign ? -f : f;
        }
    } else if (exp == 31) {
        x = sign | 0x7f800000u | (mant << 13);
    } else {
        x = sign | ((exp - 15 + 127) << 23) | (mant << 13);
    }
    float f;
    std::memcpy(&f, &x, 4);
    return f;
}
inline half4 to_half4(float a, float b, float c, float d) {
    return half4{float_to_half_bits(a), float_to_half_bits(b), float_to_half_bits(c), float_to_half_bits(d)};
}
inline float4v from_half4(half4 h) {
    return float4v{half_bits_to_float(h[0]), half_bits_to_float(h[1]), half_bits_to_float(h[2]), half_bits_to_float(h[3])};
}
#endif

// The mappings of uninitialized_allocator's large buffers: common/huge_pages.hpp.
using tvvr::huge_page_bytes;
using tvvr::map_huge;
using tvvr::round_up_small;
using tvvr::unmap_huge;

// An allocator that leaves new elements uninitialized: the init stage overwrites every voxel,
// and zero-filling 12 bytes a voxel first costs as much as computing the gradients. Buffers of
// 2 MiB and more are mapped on 2 MiB boundaries and advised as transparent huge pages: the ray
// caster's gathers then walk 8 pages instead of 4096 for a 128^3 brick (TLB misses), and a fresh
// buffer costs one page fault per 2 MiB instead of per 4 KiB.
template <class T>
struct uninitialized_allocator : std::allocator<T> {
    using value_type = T;
    template <class U>
    struct rebind {
        using other = uninitialized_allocator<U>;
    };
    uninitialized_allocator() = default;
    template <class U>
    uninitialized_allocator(const uninitialized_allocator<U>&) {}
    T* allocate(std::size_t n) {
        if (n > SIZE_MAX / sizeof(T)) throw std::bad_alloc();
        const std::size_t bytes = n * sizeof(T);
        if (bytes < huge_page_bytes) return std::allocator<T>::allocate(n);
        return static_cast<T*>(map_huge(round_up_small(bytes)));
    }
    void deallocate(T* p, std::size_t n) noexcept {
        const std::size_t bytes = n * sizeof(T);
        if (bytes < huge_page_bytes)
            std::allocator<T>::deallocate(p, n);
        else
            unmap_huge(p, round_up_small(bytes));
    }
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... A>
    void construct(U* p, A&&... a) {
        ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }
    friend bool operator==(const uninitialized_allocator&, const uninitialized_allocator&) { return true; }

};

// Everything is indexed over data_box, x fastest; positions in the public accessors are global
// voxel indices (the same numbers in every brick of a decomposition).
struct brick {
    box3 data_box;        // the voxels held: core, the plane at core.hi, and the ghost layer
    box3 core;            // the sample positions this brick owns (decompose.hpp's rule)
    dims3 volume_dims;
    std::array<std::int64_t, 3> size{};  // extents of data_box
    // What the ray caster reads: one 64-bit word per voxel, so a shaded trilinear sample is 8
    // loads (4 loads of neighbouring pairs a lane in SIMD) instead of 8 for the values plus 8 for the gradients.
    // Lanes 0..2: the central differences of the values, normalized to [0, 1] over the series'
    // value range, in normalized value per voxel length
    // (gx, gy, gz) as half floats; exact at every voxel a sample of this brick can touch (lo..hi per
    // axis), one-sided only at the faces of the volume, where the whole-volume render does the
    // same. Lane 3: the value quantized to a multiple of 2^-15 (value_code), or nan_code.
    std::vector<half4, uninitialized_allocator<half4>> voxels;
    // The value code: round(value * value_scale), 0..65534, decoded as code * (1 / value_scale) in
    // both kernels (an error of at most 7.7e-6, 0.008 of a table entry); nan_code marks NaN.
    static constexpr float value_scale = 65534.0f;
    static constexpr std::uint16_t nan_code = 0xFFFF;

    // Empty-space skipping: macro cells of 2^cell_shift sample cells per axis. cell_range holds the
    // min and max value over the voxels a sample in the cell interpolates, widened by one voxel.
    static constexpr int cell_shift = 3;
    std::array<std::int64_t, 3> cells{};
    std::vector<std::array<float, 2>> cell_range;
    // Voxels of the core that are masked: NaN or infinite (a reader's fill value is NaN), or <= 0
    // on the log scale. Their values are NaN, and every sample that interpolates one takes the
    // map's NaN colour (transparent without one).
    std::uint64_t nonfinite = 0;
    // Whether any voxel of the data box (ghost layer included) is NaN or infinite: a transfer
    // function with a NaN colour then turns empty-space skipping off for this brick (macro cells
    // do not see NaN), so every NaN sample is composited in every decomposition alike.
    bool has_nan = false;

    // The position of local voxel (lx, ly, lz) in `voxels`, separable per axis:
    // sum over a of (l_a >> shift) * outer_a + (l_a & mask) * inner_a. Linear order (x fastest):
    // shift 0, mask 0, outer = the axis' stride. Blocked order (8^3 blocks of 512 words, 4 KiB,
    // x fastest inside and between blocks): shift 3, mask 7, inner 1, 8, 64 and outer the block
    // strides times 512. Both kernels compute a corner's position with exactly this formula.
    struct axis_order {
        int shift = 0;
        std::int64_t mask = 0, outer = 0, inner = 0;
        std::int64_t part(std::int64_t l) const { return (l >> shift) * outer + (l & mask) * inner; }
    };
    std::array<axis_order, 3> order{};
    bool blocked = false;
    std::size_t word_index(std::int64_t lx, std::int64_t ly, std::int64_t lz) const {
        return static_cast<std::size_t>(order[0].part(lx) + order[1].part(ly) + order[2].part(lz));
    }
    std::size_t word_index_global(std::int64_t x, std::int64_t y, std::int64_t z) const {
        return word_index(x - data_box.lo[0], y - data_box.lo[1], z - data_box.lo[2]);
    }
    std::array<float, 3> gradient(std::int64_t x, std::int64_t y, std::int64_t z) const {
        const float4v g = from_half4(voxels[word_index_global(x, y, z)] & half4{0xFFFF, 0xFFFF, 0xFFFF, 0});
        return {g[0], g[1], g[2]};
    }
    // The value as the ray caster sees it (quantized; NaN for nan_code).
    float sampled_value(std::int64_t x, std::int64_t y, std::int64_t z) const {
        const std::uint16_t c = voxels[word_index_global(x, y, z)][3];
        return c == nan_code ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(c) * (1.0f / value_scale);
    }
};

// The init stage ("initialize renderer"). `raw` holds the voxels of data_box in `type`, x
// fastest, native byte order; `core` is the brick's owned region and data_box its data box as
// decomposition::data_box gives it (or the whole volume for a single brick). Values map from
// `range` to [0, 1] on `scale` (linearly, or their log10 from log10 lo to log10 hi, where the
// range must be positive and values <= 0 become NaN) and are clamped. Pure: the returned brick owns copies of everything.
// Throws tvvr::error when sizes disagree or the boxes do not nest.
// The order of brick::voxels: x fastest (the default: the faster frame, init and ray cast
// together, docs/rendering.md) or 8^3 blocks (a faster ray cast, a slower init).
enum class voxel_order { linear, blocked };

brick init_brick(std::span<const std::byte> raw, scalar_type type, box3 data_box, box3 core, dims3 volume_dims,
                 value_range range, voxel_order order = voxel_order::linear, value_scale scale = value_scale::linear);

// The same into `out`, reusing its buffers: a node that keeps one brick from step to step
// saves the page faults of fresh memory (a third of the init time for 128^3 on this machine).
void init_brick(brick& out, std::span<const std::byte> raw, scalar_type type, box3 data_box, box3 core, dims3 volume_dims,
                value_range range, voxel_order order = voxel_order::linear, value_scale scale = value_scale::linear);

// The voxels of a data box inside a larger array, x fastest: voxel (x, y, z) of the box (local
// indices) is at x + y * row_stride + z * plane_stride voxels from the start of `bytes`. A node
// reads its brick this way straight out of the step the host read (no cut copy of its box);
// the whole step is row_stride = dims.x, plane_stride = dims.x * dims.y, offset to the box's lo.
struct voxel_view {
    std::span<const std::byte> bytes;
    std::int64_t row_stride = 0, plane_stride = 0;
};

// The same as the reuse overload above, reading data_box out of `raw`: the same brick, bit for
// bit, as from a copy of the box. Throws tvvr::error when the view does not hold the box.
void init_brick(brick& out, voxel_view raw, scalar_type type, box3 data_box, box3 core, dims3 volume_dims,
                value_range range, voxel_order order = voxel_order::linear, value_scale scale = value_scale::linear);

// Sizes b's buffers for a brick of `data_box` in `order` and touches every page, so that the first
// init_brick into b (the reuse overload, same box) pays no page faults: a node calls it before
// its first step arrives, while the host is still reading.
void prepare_brick(brick& b, box3 data_box, voxel_order order = voxel_order::linear);

}  // namespace tvvr::render
