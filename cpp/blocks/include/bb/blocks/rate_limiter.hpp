// Rate limiter, sample-time based (Simulink's Rate Limiter): the output moves
// toward the input by at most rising*Ts up and falling*Ts down per hit,
//   y[k] = y[k-1] + clamp(u[k] - y[k-1], -falling Ts, rising Ts),
// element-wise, Ts the block's period; y[-1] = initial. Both slopes are
// positive numbers (units/s): `falling` is the magnitude of the fastest fall
// (Simulink writes it as a negative slew rate). Direct feedthrough.
#pragma once

#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bb::blocks {

struct RateLimiterOptions {
  double rising = 1.0;   // units/s, > 0
  double falling = 1.0;  // units/s, > 0 (the fall's magnitude)
  std::size_t width = 1;
  double initial = 0.0;  // the output before the first hit
  double sample_period = 0.0;
  std::string input_port = "u";
  std::string output_port = "y";
};

class RateLimiter : public Block {
 public:
  explicit RateLimiter(const RateLimiterOptions& options, std::string name = "rate_limiter");
  void initialize(Context& ctx) override;
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  void update(Context& ctx, const Inputs& u) override;
  const RateLimiterOptions& options() const { return options_; }
  // rising, falling: the next hit's output moves at the new slope (the held
  // output keeps its value, and the update of a hit already output uses the
  // steps that output did, so state and output agree).
  std::vector<std::string> tunable_parameters() const override { return {"rising", "falling"}; }
  double tunable_value(const std::string& key) const override;
  void tune(const std::string& key, double value) override;

 private:
  // The largest step down (< 0) and up (> 0) in one hit, at period ts_, for the next output.
  void set_steps();

  RateLimiterOptions options_;
  double next_lower_ = 0.0;  // -falling * Ts
  double next_upper_ = 0.0;  // rising * Ts
  double lower_ = 0.0;       // the steps the last output used, which its update uses
  double upper_ = 0.0;
  double ts_ = 0.0;     // the period of the current run (set at initialize)
};

}  // namespace bb::blocks
