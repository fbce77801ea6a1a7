// The one translation unit that compiles Asio's implementation (ASIO_SEPARATE_COMPILATION).
// A libstdc++ header first: Asio chooses aligned_alloc/free over operator new/delete only when
// _GLIBCXX_HAVE_ALIGNED_ALLOC is defined, which <cstddef> does. Including Asio first made this
// file choose new/delete while every other file chose aligned_alloc/free, so Asio's recycled
// handler memory was allocated by one and freed by the other (an ODR violation; ASan:
// alloc-dealloc-mismatch in thread_info_base::~thread_info_base).
#include <cstddef>

#include <asio/impl/src.hpp>
