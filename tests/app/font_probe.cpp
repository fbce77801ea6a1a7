// The annotation font made and drawn with, in a process of its own, for test_memory.cpp's sweep
// of allocation failures (tests/support/fail_malloc.cpp preloaded): FreeType's allocations are
// malloc's, which no in-process operator new can make fail. Prints a digest of the drawn pixels
// on stdout and exits 0, or prints the error's one line on stderr and exits 1.
#include <cstdint>
#include <cstdio>
#include <exception>

#include "output/text.hpp"

int main() {
    try {
        const tvvr::output::font f(9);
        tvvr::output::rgb_image img(96, 16);
        f.draw(img, 1, 12, "step 1 / 3 AVWa", {255, 255, 255});
        std::uint64_t h = 1469598103934665603ull;  // FNV-1a
        for (const unsigned char c : img.rgb) h = (h ^ c) * 1099511628211ull;
        std::printf("%016llx %d\n", static_cast<unsigned long long>(h), f.width("step 1 / 3 AVWa"));
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
}
