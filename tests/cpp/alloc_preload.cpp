// bench/alloc_counter.cpp as a library to preload into another program
// (LD_PRELOAD): tests/python/test_no_alloc.py runs Python under it and
// reads the count through this C entry point (ctypes).
#include <cstddef>

#include "../../bench/alloc_counter.hpp"

extern "C" {
// malloc + calloc + realloc calls made so far by the whole process.
std::size_t bb_allocation_count();
std::size_t bb_allocation_count() { return bbbench::allocation_count(); }
}
