#include "bb/blocks/sources.hpp"

#include <cmath>

#include "bb/block_api/parameter_error.hpp"

namespace bb::blocks {

Constant::Constant(std::vector<double> value, std::string name)
    : Block(std::move(name)), value_(std::move(value)) {
  if (value_.empty()) throw ParameterError("Constant '" + this->name() + "'", "value", "is empty");
  for (double v : value_) require_finite("Constant '" + this->name() + "'", "value", v);
  declare_output("y", value_.size());
}

void Constant::outputs(Context& /*ctx*/, const Inputs& /*u*/, const Outputs& y) {
  for (std::size_t i = 0; i < value_.size(); ++i) y[0][i] = value_[i];
}

Step::Step(double time, double initial, double final_value, std::string name)
    : Block(std::move(name)), time_(time), initial_(initial), final_(final_value) {
  const std::string owner = "Step '" + this->name() + "'";
  require_finite(owner, "time", time_);
  require_finite(owner, "initial", initial_);
  require_finite(owner, "final", final_);
  declare_output("y", 1);
}

void Step::outputs(Context& ctx, const Inputs& /*u*/, const Outputs& y) {
  // Half a base step of slack so a step time on the grid switches on that step.
  y[0][0] = ctx.time() + 0.5 * ctx.base_dt() >= time_ ? final_ : initial_;
}

Pulse::Pulse(double amplitude, double period, double width, double delay, std::string name)
    : Block(std::move(name)), amplitude_(amplitude), period_(period), width_(width), delay_(delay) {
  const std::string owner = "Pulse '" + this->name() + "'";
  require_finite(owner, "amplitude", amplitude_);
  require_positive(owner, "period", period_);
  require_non_negative(owner, "width", width_);
  if (width_ > period_) throw ParameterError(owner, "width", width_, "width <= period");
  require_non_negative(owner, "delay", delay_);
  declare_output("y", 1);
}

void Pulse::outputs(Context& ctx, const Inputs& /*u*/, const Outputs& y) {
  const double t = ctx.time() + 0.5 * ctx.base_dt() - delay_;
  if (t < 0.0) {
    y[0][0] = 0.0;
    return;
  }
  const double phase = std::fmod(t, period_);
  y[0][0] = phase < width_ ? amplitude_ : 0.0;
}

Sine::Sine(double amplitude, double frequency_hz, double phase, double bias, std::string name)
    : Block(std::move(name)),
      amplitude_(amplitude),
      omega_(2.0 * M_PI * frequency_hz),
      phase_(phase),
      bias_(bias) {
  const std::string owner = "Sine '" + this->name() + "'";
  require_finite(owner, "amplitude", amplitude_);
  require_non_negative(owner, "frequency_hz", frequency_hz);
  require_finite(owner, "phase", phase_);
  require_finite(owner, "bias", bias_);
  declare_output("y", 1);
}

void Sine::outputs(Context& ctx, const Inputs& /*u*/, const Outputs& y) {
  y[0][0] = bias_ + amplitude_ * std::sin(omega_ * ctx.time() + phase_);
}

}  // namespace bb::blocks
