#include "bb/blocks/state_space.hpp"

#include "bb/block_api/parameter_error.hpp"

namespace bb::blocks {

namespace {
// Flattens `rows` (rows x cols) row-major; ParameterError naming the matrix on a bad shape.
std::vector<double> flatten(const std::vector<std::vector<double>>& rows, std::size_t n_rows, std::size_t n_cols,
                            const std::string& owner, const char* matrix) {
  if (rows.size() != n_rows) {
    throw ParameterError(owner, matrix, "has " + std::to_string(rows.size()) + " rows, expected " +
                                            std::to_string(n_rows));
  }
  std::vector<double> flat;
  flat.reserve(n_rows * n_cols);
  for (std::size_t i = 0; i < n_rows; ++i) {
    if (rows[i].size() != n_cols) {
      throw ParameterError(owner, matrix, "row " + std::to_string(i) + " has " + std::to_string(rows[i].size()) +
                                              " columns, expected " + std::to_string(n_cols));
    }
    for (double v : rows[i]) {
      require_finite(owner, matrix, v);
      flat.push_back(v);
    }
  }
  return flat;
}
}  // namespace

StateSpace::StateSpace(StateSpaceOptions o, std::string name)
    : Block(std::move(name)), n_(o.a.size()), m_(o.input_ports.size()), p_(o.output_ports.size()) {
  const std::string owner = "StateSpace '" + this->name() + "'";
  if (p_ == 0) throw ParameterError(owner, "outputs", "needs at least one output port name");
  a_ = flatten(o.a, n_, n_, owner, "A");
  b_ = flatten(o.b, n_, m_, owner, "B");
  c_ = flatten(o.c, p_, n_, owner, "C");
  d_ = flatten(o.d, p_, m_, owner, "D");
  std::vector<double> x0 = o.x0.empty() ? std::vector<double>(n_, 0.0) : o.x0;
  if (x0.size() != n_) {
    throw ParameterError(owner, "x0", "has " + std::to_string(x0.size()) + " values, expected " + std::to_string(n_));
  }
  if (!o.offset.empty() && o.offset.size() != n_) {
    throw ParameterError(owner, "offset", "has " + std::to_string(o.offset.size()) + " values, expected " +
                                              std::to_string(n_) + " or none");
  }
  for (double v : o.offset) require_finite(owner, "offset", v);
  offset_ = std::move(o.offset);
  for (std::size_t j = 0; j < m_; ++j) {
    bool feedthrough = false;
    for (std::size_t i = 0; i < p_; ++i) feedthrough = feedthrough || d_[i * m_ + j] != 0.0;
    declare_input(o.input_ports[j], 1, feedthrough);
  }
  for (const std::string& port : o.output_ports) declare_output(port, 1);
  declare_discrete_state(std::move(x0));
  set_sample_time(SampleTime{o.sample_period, 0.0});
  next_.assign(n_, 0.0);
}

void StateSpace::outputs(Context& ctx, const Inputs& u, const Outputs& y) {
  const Span<double> x = ctx.state();
  for (std::size_t i = 0; i < p_; ++i) {
    double v = 0.0;
    for (std::size_t j = 0; j < n_; ++j) v += c_[i * n_ + j] * x[j];
    for (std::size_t j = 0; j < m_; ++j) {
      if (d_[i * m_ + j] != 0.0) v += d_[i * m_ + j] * u[j][0];
    }
    y[i][0] = v;
  }
}

void StateSpace::update(Context& ctx, const Inputs& u) {
  const Span<double> x = ctx.state();
  for (std::size_t i = 0; i < n_; ++i) {
    double v = 0.0;
    for (std::size_t j = 0; j < n_; ++j) v += a_[i * n_ + j] * x[j];
    for (std::size_t j = 0; j < m_; ++j) v += b_[i * m_ + j] * u[j][0];
    if (!offset_.empty()) v += offset_[i];
    next_[i] = v;
  }
  for (std::size_t i = 0; i < n_; ++i) x[i] = next_[i];
}

}  // namespace bb::blocks
