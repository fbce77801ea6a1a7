// make_timeline(): the selected steps, their times, and the frames placed between them.
#include "pipeline/timeline.hpp"

#include <cassert>
#include <charconv>
#include <cmath>

#include "common/error.hpp"

namespace tvvr::pipeline {

step_selection parse_step_selection(const std::string& text) {
    step_selection sel;
    int* fields[3] = {&sel.first, &sel.last, &sel.stride};
    int n = 0;
    const char* p = text.data();
    const char* end = text.data() + text.size();
    auto bad = [&] {
        return tvvr::usage_error("--steps " + text + ": expected FIRST:LAST[:STRIDE], step indices from 0 (inclusive)");
    };
    while (true) {
        if (n == 3) throw bad();
        const auto [q, ec] = std::from_chars(p, end, *fields[n]);
        if (ec != std::errc{} || q == p) throw bad();
        ++n;
        p = q;
        if (p == end) break;
        if (*p != ':') throw bad();
        ++p;
    }
    if (n == 1) sel.last = sel.first;
    if (sel.first < 0 || sel.last < 0) throw bad();
    if (sel.stride < 1) throw tvvr::usage_error("--steps " + text + ": the stride must be at least 1");
    if (sel.last < sel.first) throw tvvr::usage_error("--steps " + text + ": LAST comes before FIRST");
    return sel;
}

timeline make_timeline(const series& s, const std::optional<step_selection>& sel, int frames, time_interpolation interp) {
    timeline t;
    t.interpolation = interp;
    const int n = s.size();
    if (sel) {
        const int last = sel->last < 0 ? n - 1 : sel->last;
        if (sel->first >= n || last >= n)
            throw tvvr::error("--steps " + std::to_string(sel->first) + ":" + std::to_string(last) + ": the series has steps 0 to " +
                              std::to_string(n - 1));
        for (int i = sel->first; i <= last; i += sel->stride) t.steps.push_back(i);
    } else {
        for (int i = 0; i < n; ++i) t.steps.push_back(i);
    }
    if (t.steps.empty()) throw tvvr::error("--steps: selects no step");
    if (frames < 0) throw tvvr::error("--frames " + std::to_string(frames) + ": must be at least 1");

    t.physical_times = true;
    for (std::size_t i = 0; i < t.steps.size(); ++i) {
        const std::optional<double> at = s.time_of(t.steps[i]);
        if (!at || !std::isfinite(*at) || (i > 0 && !(*at > t.step_times.back()))) {
            t.physical_times = false;
            break;
        }
        t.step_times.push_back(*at);
    }
    if (!t.physical_times) {
        t.step_times.clear();
        for (int st : t.steps) t.step_times.push_back(st);
    }

    const int count = frames == 0 ? static_cast<int>(t.steps.size()) : frames;
    const double t0 = t.step_times.front(), t1 = t.step_times.back();
    std::size_t i = 0;  // the interval [step_times[i], step_times[i + 1]) the frame falls in
    const std::size_t last = t.steps.size() - 1;
    t.frames.reserve(static_cast<std::size_t>(count));
    for (int f = 0; f < count; ++f) {
        frame_point p;
        p.number = f;
        if (frames == 0) p.time = t.step_times[static_cast<std::size_t>(f)];
        else if (count == 1 || f == count - 1) p.time = count == 1 ? t0 : t1;
        else p.time = t0 + (t1 - t0) * (static_cast<double>(f) / static_cast<double>(count - 1));
        while (i < last && p.time >= t.step_times[i + 1]) ++i;
        p.step0 = p.step1 = t.steps[i];
        if (i < last) {
            const double a = t.step_times[i], b = t.step_times[i + 1];
            double w = (p.time - a) / (b - a);
            constexpr double snap = 1e-9;
            if (w < snap) w = 0;
            if (w > 1 - snap) {  // on the next step, up to rounding
                ++i;
                p.step0 = p.step1 = t.steps[i];
                w = 0;
            }
            if (w > 0) {
                if (interp == time_interpolation::nearest) {
                    p.step0 = p.step1 = w < 0.5 ? t.steps[i] : t.steps[i + 1];
                } else {
                    p.step1 = t.steps[i + 1];
                    p.weight = static_cast<float>(w);
                }
            }
        }
        t.frames.push_back(p);
    }
    return t;
}

scalar_type blend_type(scalar_type t) {
    return scalar_size(t) <= 2 || t == scalar_type::f32 ? scalar_type::f32 : scalar_type::f64;
}

}  // namespace tvvr::pipeline
