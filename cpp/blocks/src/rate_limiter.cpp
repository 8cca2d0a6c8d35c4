#include "bb/blocks/rate_limiter.hpp"

#include <algorithm>
#include <cmath>

#include "bb/block_api/parameter_error.hpp"

namespace bb::blocks {

RateLimiter::RateLimiter(const RateLimiterOptions& options, std::string name)
    : Block(std::move(name)), options_(options) {
  const std::string owner = "RateLimiter '" + this->name() + "'";
  require_positive(owner, "rising", options_.rising);
  require_positive(owner, "falling", options_.falling);
  require_finite(owner, "initial", options_.initial);
  require_non_negative(owner, "sample_period", options_.sample_period);
  declare_input(options_.input_port, options_.width, /*direct_feedthrough=*/true);
  declare_output(options_.output_port, options_.width);
  declare_discrete_state(std::vector<double>(options_.width, options_.initial));  // y[k-1]
  set_sample_time(SampleTime{options_.sample_period, 0.0});
}

void RateLimiter::set_steps() {
  next_lower_ = -(options_.falling * ts_);
  next_upper_ = options_.rising * ts_;
}

void RateLimiter::initialize(Context& ctx) {
  ts_ = ctx.sample_period();
  set_steps();
  lower_ = next_lower_;
  upper_ = next_upper_;
}

double RateLimiter::tunable_value(const std::string& key) const {
  if (key == "rising") return options_.rising;
  if (key == "falling") return options_.falling;
  return Block::tunable_value(key);
}

void RateLimiter::tune(const std::string& key, double value) {
  if (key != "rising" && key != "falling") return Block::tune(key, value);  // throws: not tunable
  if (!(value > 0.0) || !std::isfinite(value)) {  // the message only for a refused value: no allocation
    throw ParameterError("RateLimiter '" + name() + "'", key, value, "a finite number > 0, units/s");
  }
  (key == "rising" ? options_.rising : options_.falling) = value;
  set_steps();  // before the first run ts_ is 0; initialize sets the steps again
}

void RateLimiter::outputs(Context& ctx, const Inputs& u, const Outputs& y) {
  lower_ = next_lower_;  // a tune takes effect here, not between this output and its update
  upper_ = next_upper_;
  const Span<double> x = ctx.state();
  for (std::size_t i = 0; i < x.size(); ++i) y[0][i] = x[i] + std::clamp(u[0][i] - x[i], lower_, upper_);
}

void RateLimiter::update(Context& ctx, const Inputs& u) {
  // The output of this hit, computed as outputs() does, becomes y[k-1] of the next.
  const Span<double> x = ctx.state();
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = x[i] + std::clamp(u[0][i] - x[i], lower_, upper_);
}

}  // namespace bb::blocks
