#include "bb/block_api/sample_time.hpp"

#include <cmath>
#include <sstream>

#include "bb/block_api/diagram_error.hpp"

namespace bb {

namespace {
// Whole number of base steps in `seconds`, or -1 when it is not one.
std::int64_t whole_steps(double seconds, double base_dt) {
  const double ratio = seconds / base_dt;
  const double rounded = std::round(ratio);
  if (std::fabs(ratio - rounded) > 1e-9 * std::fmax(1.0, std::fabs(ratio))) return -1;
  return static_cast<std::int64_t>(rounded);
}
}  // namespace

SampleHits resolve_sample_time(const SampleTime& st, double base_dt, const std::string& block) {
  if (st.is_inherited()) return {};
  std::ostringstream why;
  const std::int64_t period = whole_steps(st.period, base_dt);
  const std::int64_t offset = whole_steps(st.offset, base_dt);
  if (period < 1) {
    why << "block '" << block << "': sample period " << st.period
        << " s is not a whole multiple of the base step " << base_dt << " s";
  } else if (offset < 0 || offset >= period) {
    why << "block '" << block << "': sample offset " << st.offset
        << " s must be a whole number of base steps (" << base_dt << " s) in [0, period = "
        << st.period << " s)";
  } else {
    return {period, offset};
  }
  throw DiagramError(why.str());
}

}  // namespace bb
