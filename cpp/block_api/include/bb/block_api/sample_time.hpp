// Sample times: a period and offset in seconds, or "inherited" (every base step).
#pragma once

#include <cstdint>
#include <string>

namespace bb {

struct SampleTime {
  double period = 0.0;  // <= 0: inherited, the block runs at every base step
  double offset = 0.0;  // first hit at t = offset; 0 <= offset < period

  static SampleTime inherited() { return {}; }
  static SampleTime discrete(double period, double offset = 0.0) { return {period, offset}; }
  bool is_inherited() const { return period <= 0.0; }
};

// A sample time resolved against the engine's base step, in whole base steps.
struct SampleHits {
  std::int64_t period_steps = 1;
  std::int64_t offset_steps = 0;

  bool hit(std::int64_t step) const {
    return step >= offset_steps && (step - offset_steps) % period_steps == 0;
  }
};

// Resolves `st` against `base_dt`; the period and offset must be whole
// multiples of base_dt (to 1e-9 relative), else DiagramError naming `block`.
SampleHits resolve_sample_time(const SampleTime& st, double base_dt, const std::string& block);

}  // namespace bb
