#include "bb/blocks/state_feedback.hpp"

#include <cmath>

#include "bb/block_api/parameter_error.hpp"

namespace bb::blocks {

StateFeedback::StateFeedback(StateFeedbackOptions options, std::string name)
    : Block(std::move(name)), options_(std::move(options)) {
  const std::string owner = "StateFeedback '" + this->name() + "'";
  if (options_.k.empty() || options_.k.size() != options_.state_ports.size()) {
    throw ParameterError(owner, "k", "needs one gain per state port (" +
                                         std::to_string(options_.state_ports.size()) + "), got " +
                                         std::to_string(options_.k.size()));
  }
  for (std::size_t i = 0; i < options_.k.size(); ++i) {
    require_finite(owner, "k[" + std::to_string(i) + "]", options_.k[i]);
  }
  if (!options_.x_op.empty() && options_.x_op.size() != options_.k.size()) {
    throw ParameterError(owner, "x_op", "needs one value per state port (" + std::to_string(options_.k.size()) +
                                            ") or none, got " + std::to_string(options_.x_op.size()));
  }
  for (std::size_t i = 0; i < options_.x_op.size(); ++i) {
    require_finite(owner, "x_op[" + std::to_string(i) + "]", options_.x_op[i]);
  }
  require_finite(owner, "u_op", options_.u_op);
  require_finite(owner, "nbar", options_.nbar);
  require_finite(owner, "reference", options_.reference);
  require_non_negative(owner, "sample_period", options_.sample_period);
  for (const std::string& port : options_.state_ports) declare_input(port, 1);
  if (options_.reference_input) in_reference_ = declare_input("reference", 1);
  declare_output(options_.output_port, 1);
  set_sample_time(SampleTime{options_.sample_period, 0.0});
}

void StateFeedback::outputs(Context& /*ctx*/, const Inputs& u, const Outputs& y) {
  const double r = options_.reference_input ? u[in_reference_][0] : options_.reference;
  double out = options_.nbar * r;
  if (options_.x_op.empty()) {  // no operating point: exactly nbar*r - K x
    for (std::size_t i = 0; i < options_.k.size(); ++i) out -= options_.k[i] * u[i][0];
  } else {
    for (std::size_t i = 0; i < options_.k.size(); ++i) out -= options_.k[i] * (u[i][0] - options_.x_op[i]);
    out += options_.u_op;
  }
  y[0][0] = out;
}

std::vector<std::string> StateFeedback::tunable_parameters() const {
  std::vector<std::string> keys;
  for (std::size_t i = 0; i < options_.k.size(); ++i) keys.push_back("k" + std::to_string(i));
  keys.emplace_back("nbar");
  keys.emplace_back("reference");
  return keys;
}

namespace {
// The options field behind a tunable key (double* or const double*); nullptr if none.
template <class Options>
auto tunable_field(Options& o, const std::string& key) -> decltype(&o.nbar) {
  if (key == "nbar") return &o.nbar;
  if (key == "reference") return &o.reference;
  for (std::size_t i = 0; i < o.k.size(); ++i) {
    if (key == "k" + std::to_string(i)) return &o.k[i];
  }
  return nullptr;
}
}  // namespace

double StateFeedback::tunable_value(const std::string& key) const {
  const double* f = tunable_field(options_, key);
  return f != nullptr ? *f : Block::tunable_value(key);
}

void StateFeedback::tune(const std::string& key, double value) {
  double* f = tunable_field(options_, key);
  if (f == nullptr) return Block::tune(key, value);  // throws: not tunable
  if (!std::isfinite(value)) {  // the message only for a refused value: no allocation
    throw ParameterError("StateFeedback '" + name() + "'", key, value, "a finite number");
  }
  *f = value;
}

}  // namespace bb::blocks
