#include "bb/blocks/pid.hpp"

#include <algorithm>
#include <cmath>

#include "bb/block_api/parameter_error.hpp"

namespace bb::blocks {

Pid::Pid(const PidOptions& options, std::string name) : Block(std::move(name)), options_(options) {
  const std::string owner = "PID '" + this->name() + "'";
  require_finite(owner, "kp", options_.kp);
  require_finite(owner, "ki", options_.ki);
  require_finite(owner, "kd", options_.kd);
  require_positive(owner, "n", options_.n);
  require_finite(owner, "b", options_.b);
  require_finite(owner, "c", options_.c);
  require_finite(owner, "setpoint", options_.setpoint);
  require_finite(owner, "u_offset", options_.u_offset);
  require_non_negative(owner, "sample_period", options_.sample_period);
  if (!(options_.u_min < options_.u_max)) {
    throw ParameterError(owner, "u_min", options_.u_min, "u_min < u_max (u_max = " +
                                                             std::to_string(options_.u_max) + ")");
  }
  in_measurement_ = declare_input(options_.measurement_port, 1);
  if (options_.setpoint_input) in_setpoint_ = declare_input("setpoint", 1);
  declare_output(options_.output_port, 1);
  declare_discrete_state(std::vector<double>(kStateSize, 0.0));
  set_sample_time(SampleTime{options_.sample_period, 0.0});
}

void Pid::initialize(Context& /*ctx*/) { e_ = e_d_ = d_ = v_ = 0.0; }

double Pid::setpoint(const Inputs& u) const {
  return options_.setpoint_input ? u[in_setpoint_][0] : options_.setpoint;
}

void Pid::outputs(Context& ctx, const Inputs& u, const Outputs& y) {
  Span<double> s = ctx.state();
  const double ts = ctx.sample_period();
  const double r = setpoint(u);
  const double y_meas = u[in_measurement_][0];
  e_ = r - y_meas;
  e_d_ = options_.c * r - y_meas;
  const double e_d_prev = s[kStarted] != 0.0 ? s[kPrevDerivativeError] : e_d_;
  d_ = (s[kDerivative] + options_.kd * options_.n * (e_d_ - e_d_prev)) / (1.0 + options_.n * ts);
  v_ = options_.kp * (options_.b * r - y_meas) + s[kIntegral] + d_;
  if (options_.u_offset != 0.0) v_ += options_.u_offset;  // without one: exactly the plain PID
  y[0][0] = std::clamp(v_, options_.u_min, options_.u_max);
}

void Pid::update(Context& ctx, const Inputs& /*u*/) {
  Span<double> s = ctx.state();
  const double step = options_.ki * ctx.sample_period() * e_;
  const bool winding_up = (v_ > options_.u_max && step > 0.0) || (v_ < options_.u_min && step < 0.0);
  if (!winding_up) s[kIntegral] += step;
  s[kDerivative] = d_;
  s[kPrevDerivativeError] = e_d_;
  s[kStarted] = 1.0;
}

std::vector<std::string> Pid::tunable_parameters() const { return {"kp", "ki", "kd", "n", "setpoint"}; }

namespace {
// The options field behind a tunable key (double* or const double*); nullptr if none.
template <class Options>
auto tunable_field(Options& o, const std::string& key) -> decltype(&o.kp) {
  if (key == "kp") return &o.kp;
  if (key == "ki") return &o.ki;
  if (key == "kd") return &o.kd;
  if (key == "n") return &o.n;
  if (key == "setpoint") return &o.setpoint;
  return nullptr;
}
}  // namespace

double Pid::tunable_value(const std::string& key) const {
  const double* field = tunable_field(options_, key);
  return field != nullptr ? *field : Block::tunable_value(key);
}

void Pid::tune(const std::string& key, double value) {
  double* field = tunable_field(options_, key);
  if (field == nullptr) return Block::tune(key, value);  // throws: not tunable
  // The message (a string) is made only for a refused value: a tune between steps allocates nothing.
  const bool valid = key == "n" ? value > 0.0 && std::isfinite(value) : std::isfinite(value);
  if (!valid) {
    throw ParameterError("PID '" + name() + "'", key, value, key == "n" ? "a finite number > 0" : "a finite number");
  }
  *field = value;
}

}  // namespace bb::blocks
