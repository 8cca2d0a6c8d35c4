#include "bb/blocks/low_pass.hpp"

#include <cmath>

#include "bb/block_api/parameter_error.hpp"

namespace bb::blocks {

LowPass::LowPass(const LowPassOptions& options, std::string name)
    : Block(std::move(name)), options_(options) {
  const std::string owner = "LowPass '" + this->name() + "'";
  require_positive(owner, "cutoff_hz", options_.cutoff_hz);
  require_finite(owner, "initial", options_.initial);
  require_non_negative(owner, "sample_period", options_.sample_period);
  declare_input(options_.input_port, options_.width, /*direct_feedthrough=*/false);
  declare_output(options_.output_port, options_.width);
  declare_discrete_state(std::vector<double>(options_.width, options_.initial));
  set_sample_time(SampleTime{options_.sample_period, 0.0});
}

double LowPass::pole(double ts) const {
  const double tau = 1.0 / (2.0 * M_PI * options_.cutoff_hz);
  return std::exp(-ts / tau);
}

void LowPass::initialize(Context& ctx) {
  ts_ = ctx.sample_period();
  a_ = pole(ts_);
}

double LowPass::tunable_value(const std::string& key) const {
  return key == "cutoff_hz" ? options_.cutoff_hz : Block::tunable_value(key);
}

void LowPass::tune(const std::string& key, double value) {
  if (key != "cutoff_hz") return Block::tune(key, value);  // throws: not tunable
  if (!(value > 0.0) || !std::isfinite(value)) {  // the message only for a refused value: no allocation
    throw ParameterError("LowPass '" + name() + "'", key, value, "a finite number > 0, Hz");
  }
  options_.cutoff_hz = value;
  if (ts_ > 0.0) a_ = pole(ts_);  // mid-run; a later run's initialize recomputes it anyway
}

void LowPass::outputs(Context& ctx, const Inputs& /*u*/, const Outputs& y) {
  const Span<double> x = ctx.state();
  for (std::size_t i = 0; i < x.size(); ++i) y[0][i] = x[i];
}

void LowPass::update(Context& ctx, const Inputs& u) {
  const Span<double> x = ctx.state();
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = a_ * x[i] + (1.0 - a_) * u[0][i];
}

}  // namespace bb::blocks
