// A real full disk for the app suites: a small tmpfs filled to its last block (tests run as root,
// as CI does); where mounting is not allowed, the cases that need one are skipped, not passed.
#pragma once

#include <sys/mount.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <boost/test/unit_test.hpp>

#include "support/temp_dir.hpp"

namespace tvvr::test {

struct full_disk {
    std::filesystem::path dir;
    explicit full_disk(std::filesystem::path where) : dir(std::move(where)) {
        std::filesystem::create_directories(dir);
        BOOST_TEST_REQUIRE(mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=256k") == 0);
    }
    ~full_disk() { umount(dir.c_str()); }
    full_disk(const full_disk&) = delete;
    full_disk& operator=(const full_disk&) = delete;
    void fill() const {
        std::ofstream f(dir / "filler", std::ios::binary);
        const std::string block(4096, 'f');
        while (f.write(block.data(), static_cast<std::streamsize>(block.size()))) {}
    }
};

inline boost::test_tools::assertion_result can_mount_tmpfs(boost::unit_test::test_unit_id) {
    temp_dir d;
    const bool ok = mount("tmpfs", d.path().c_str(), "tmpfs", 0, "size=64k") == 0;
    if (ok) umount(d.path().c_str());
    boost::test_tools::assertion_result r(ok);
    if (!ok) r.message() << "cannot mount a tmpfs here (not root?): the full-disk case is skipped";
    return r;
}

}  // namespace tvvr::test
