// Discrete state space, Simulink's (discrete) State-Space block:
//   x[k+1] = A x[k] + B u[k],   y[k] = C x[k] + D u[k]
// with scalar named input and output ports (u and y in port order). An
// input is direct feedthrough iff its column of D is nonzero. Continuous
// systems are discretized by the caller (blockbridge.models does it with
// python-control).
#pragma once

#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bb::blocks {

struct StateSpaceOptions {
  std::vector<std::vector<double>> a, b, c, d;  // n x n, n x m, p x n, p x m
  std::vector<double> x0;                       // empty: zeros
  std::vector<std::string> input_ports;         // m names
  std::vector<std::string> output_ports;        // p names
  double sample_period = 0.0;                   // 0: every base step
  std::vector<double> offset;                   // x[k+1] = A x + B u + offset; empty: none
};

class StateSpace : public Block {
 public:
  explicit StateSpace(StateSpaceOptions options, std::string name = "state_space");
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  void update(Context& ctx, const Inputs& u) override;
  // The matrices row-major (n x n, n x m, p x n, p x m) and the offset (empty: none), as used.
  const std::vector<double>& a() const { return a_; }
  const std::vector<double>& b() const { return b_; }
  const std::vector<double>& c() const { return c_; }
  const std::vector<double>& d() const { return d_; }
  const std::vector<double>& offset() const { return offset_; }

 private:
  std::size_t n_, m_, p_;
  std::vector<double> a_, b_, c_, d_;  // row-major
  std::vector<double> offset_;         // empty: none
  std::vector<double> next_;           // scratch for update, sized once
};

}  // namespace bb::blocks
