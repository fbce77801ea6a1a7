// What this kernel allows of io_uring, probed directly with liburing, so a test that needs it
// is reported as skipped (not passed, not failed) where the kernel or the container refuses it.
#pragma once

#include <liburing.h>
#include <sys/uio.h>

#include <cstddef>
#include <cstdlib>
#include <vector>

#include <boost/test/unit_test.hpp>

namespace tvvr::test {

// Whether a ring can be set up at all (EPERM, ENOSYS or EINVAL where io_uring is disabled).
inline bool kernel_has_io_uring() {
    io_uring ring;
    if (io_uring_queue_init(2, &ring, 0) != 0) return false;
    io_uring_queue_exit(&ring);
    return true;
}

// Whether `count` buffers of `bytes` each can be registered with a ring of `count` entries,
// as the I/O manager registers its O_DIRECT bounce buffers (RLIMIT_MEMLOCK may refuse it on
// older kernels).
inline bool kernel_registers_buffers(unsigned count, std::size_t bytes) {
    io_uring ring;
    if (io_uring_queue_init(count, &ring, 0) != 0) return false;
    std::vector<void*> mem(count, nullptr);
    std::vector<iovec> iov(count);
    bool ok = true;
    for (unsigned i = 0; i < count && ok; ++i) {
        ok = posix_memalign(&mem[i], 4096, bytes) == 0;
        iov[i] = {mem[i], bytes};
    }
    ok = ok && io_uring_register_buffers(&ring, iov.data(), count) == 0;
    if (ok) io_uring_unregister_buffers(&ring);
    for (void* p : mem) std::free(p);
    io_uring_queue_exit(&ring);
    return ok;
}

// For *boost::unit_test::precondition: the test is skipped, and counted as skipped, without io_uring.
inline boost::test_tools::assertion_result needs_io_uring(boost::unit_test::test_unit_id) {
    boost::test_tools::assertion_result r(kernel_has_io_uring());
    r.message() << "this kernel (or container) refuses io_uring ring setup";
    return r;
}

}  // namespace tvvr::test
