// A brick after the init stage: normalized values, gradients and macro cells, ready to ray-cast.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "volume/box.hpp"
#include "volume/scalar.hpp"

namespace tvvr::render {

// Four half floats, loaded and converted in one instruction (F16C) when the ray caster
// interpolates gradients: 8 bytes per voxel instead of 12 or 16.
using half4 = _Float16 __attribute__((vector_size(8)));

// An allocator that leaves new elements uninitialized: the init stage overwrites every voxel,
// and zero-filling 12 bytes a voxel first costs as much as computing the gradients.
template <class T>
struct uninitialized_allocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = uninitialized_allocator<U>;
    };
    uninitialized_allocator() = default;
    template <class U>
    uninitialized_allocator(const uninitialized_allocator<U>&) {}
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... A>
    void construct(U* p, A&&... a) {
        ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }
};

// Everything is indexed over data_box, x fastest; positions in the public accessors are global
// voxel indices (the same numbers in every brick of a decomposition).
struct brick {
    box3 data_box;        // the voxels held: core, the plane at core.hi, and the ghost layer
    box3 core;            // the sample positions this brick owns (decompose.hpp's rule)
    dims3 volume_dims;
    std::array<std::int64_t, 3> size{};  // extents of data_box
    std::vector<float, uninitialized_allocator<float>> values;           // normalized to [0, 1] over the series' value range
    // Central differences of `values` per voxel in normalized value per voxel length (gx, gy, gz, 0);
    // exact at every voxel a sample of this brick can touch (lo..hi per axis), one-sided only at
    // the faces of the volume, where the whole-volume render does the same.
    std::vector<half4, uninitialized_allocator<half4>> gradients;

    // Empty-space skipping: macro cells of 2^cell_shift sample cells per axis. cell_range holds the
    // min and max value over the voxels a sample in the cell interpolates, widened by one voxel.
    static constexpr int cell_shift = 3;
    std::array<std::int64_t, 3> cells{};
    std::vector<std::array<float, 2>> cell_range;

    std::size_t index(std::int64_t x, std::int64_t y, std::int64_t z) const {
        return static_cast<std::size_t>((x - data_box.lo[0]) + size[0] * ((y - data_box.lo[1]) + size[1] * (z - data_box.lo[2])));
    }
    float value(std::int64_t x, std::int64_t y, std::int64_t z) const { return values[index(x, y, z)]; }
    std::array<float, 3> gradient(std::int64_t x, std::int64_t y, std::int64_t z) const {
        const half4 g = gradients[index(x, y, z)];
        return {static_cast<float>(g[0]), static_cast<float>(g[1]), static_cast<float>(g[2])};
    }
};

// The init stage ("initialize renderer"). `raw` holds the voxels of data_box in `type`, x
// fastest, native byte order; `core` is the brick's owned region and data_box its data box as
// decomposition::data_box gives it (or the whole volume for a single brick). Values map linearly
// from `range` to [0, 1] and are clamped. Pure: the returned brick owns copies of everything.
// Throws tvvr::error when sizes disagree or the boxes do not nest.
brick init_brick(std::span<const std::byte> raw, scalar_type type, box3 data_box, box3 core, dims3 volume_dims,
                 value_range range);

// The same into `out`, reusing its buffers: a node that keeps one brick from step to step
// saves the page faults of fresh memory (a third of the init time for 128^3 on this machine).
void init_brick(brick& out, std::span<const std::byte> raw, scalar_type type, box3 data_box, box3 core, dims3 volume_dims,
                value_range range);

}  // namespace tvvr::render
