#include "pacing.hpp"

namespace bbpy {

double PacingStats::wake_lateness_quantile(double q) const {
  std::int64_t total = 0;
  for (std::int64_t n : wake_lateness) total += n;
  if (total == 0) return 0.0;
  const auto wanted = static_cast<std::int64_t>(q * static_cast<double>(total - 1)) + 1;
  std::int64_t seen = 0;
  for (std::size_t i = 0; i <= kBins; ++i) {
    seen += wake_lateness[i];
    if (seen >= wanted) return static_cast<double>(i + 1) * kBinSeconds;
  }
  return static_cast<double>(kBins + 1) * kBinSeconds;
}

}  // namespace bbpy
