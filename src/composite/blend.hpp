// The over operator on spans of premultiplied RGBA: the only arithmetic of compositing.
#pragma once

#include <cstddef>
#include <span>

namespace tvvr::composite {

// acc is nearer; `behind` goes under it: acc = acc + (1 - acc.a) * behind. Spans of equal length,
// 4 floats per pixel.
inline void blend_under(std::span<float> acc, std::span<const float> behind) {
    float* a = acc.data();
    const float* b = behind.data();
    const std::size_t n = acc.size();
    for (std::size_t i = 0; i < n; i += 4) {
        const float t = 1.0f - a[i + 3];
        a[i] += t * b[i];
        a[i + 1] += t * b[i + 1];
        a[i + 2] += t * b[i + 2];
        a[i + 3] += t * b[i + 3];
    }
}

// `front` is nearer; it goes over acc: acc = front + (1 - front.a) * acc.
inline void blend_over(std::span<const float> front, std::span<float> acc) {
    float* a = acc.data();
    const float* f = front.data();
    const std::size_t n = acc.size();
    for (std::size_t i = 0; i < n; i += 4) {
        const float t = 1.0f - f[i + 3];
        a[i] = f[i] + t * a[i];
        a[i + 1] = f[i + 1] + t * a[i + 1];
        a[i + 2] = f[i + 2] + t * a[i + 2];
        a[i + 3] = f[i + 3] + t * a[i + 3];
    }
}

}  // namespace tvvr::composite
