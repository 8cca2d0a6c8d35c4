#include "bb/block_api/denormals.hpp"

#if defined(__SSE__) || defined(_M_X64)
#include <xmmintrin.h>
#define BB_HAS_MXCSR 1
#endif

namespace bb {

namespace {
#if defined(BB_HAS_MXCSR)
constexpr unsigned kFlushBits = 0x8040;  // FTZ (bit 15) | DAZ (bit 6)
unsigned long long read_mode() { return _mm_getcsr(); }
void write_mode(unsigned long long mode) { _mm_setcsr(static_cast<unsigned>(mode)); }
#elif defined(__aarch64__)
constexpr unsigned long long kFlushBits = 1ull << 24;  // FPCR.FZ
unsigned long long read_mode() {
  unsigned long long v;
  __asm__ __volatile__("mrs %0, fpcr" : "=r"(v));
  return v;
}
void write_mode(unsigned long long v) { __asm__ __volatile__("msr fpcr, %0" : : "r"(v)); }
#else
constexpr unsigned long long kFlushBits = 0;
unsigned long long read_mode() { return 0; }
void write_mode(unsigned long long) {}
#endif
}  // namespace

ScopedFlushDenormals::ScopedFlushDenormals(bool enable) : active_(enable && kFlushBits != 0) {
  if (!active_) return;
  saved_ = read_mode();
  write_mode(saved_ | kFlushBits);
}

ScopedFlushDenormals::~ScopedFlushDenormals() {
  if (active_) write_mode(saved_);
}

}  // namespace bb
