// First-order low-pass 1/(tau s + 1), tau = 1/(2 pi cutoff), discretized
// exactly (zero-order hold) at the block's period Ts:
//   y[k] = x[k];  x[k+1] = a x[k] + (1 - a) u[k],  a = exp(-Ts/tau)
// Strictly proper, so the input is not direct feedthrough.
#pragma once

#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bb::blocks {

struct LowPassOptions {
  double cutoff_hz = 10.0;
  std::size_t width = 1;
  double initial = 0.0;
  double sample_period = 0.0;
  std::string input_port = "u";
  std::string output_port = "y";
};

class LowPass : public Block {
 public:
  explicit LowPass(const LowPassOptions& options, std::string name = "low_pass");
  void initialize(Context& ctx) override;
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  void update(Context& ctx, const Inputs& u) override;
  const LowPassOptions& options() const { return options_; }
  // cutoff_hz (the output keeps its value; the pole moves).
  std::vector<std::string> tunable_parameters() const override { return {"cutoff_hz"}; }
  double tunable_value(const std::string& key) const override;
  void tune(const std::string& key, double value) override;

 private:
  // The ZOH pole exp(-Ts / tau) of the cutoff at period `ts`.
  double pole(double ts) const;

  LowPassOptions options_;
  double a_ = 0.0;
  double ts_ = 0.0;  // the period of the current run (set at initialize)
};

}  // namespace bb::blocks
