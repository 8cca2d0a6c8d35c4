// State feedback u = u_op + nbar*r - K (x - x_op), one scalar input per state: about an
// operating point (x_op, u_op), the plain u = nbar*r - K x when none is given.
#pragma once

#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bb::blocks {

struct StateFeedbackOptions {
  std::vector<double> k;  // one gain per state
  double nbar = 0.0;      // reference gain
  double reference = 0.0; // used when reference_input is false
  bool reference_input = false;  // adds an input port "reference"
  // The cart-pole's state and input (the defaults of bb.blocks.StateFeedback
  // too); name them for any other plant.
  std::vector<std::string> state_ports = {"x", "x_dot", "phi", "phi_dot"};
  std::string output_port = "force";
  double sample_period = 0.0;
  // The operating point regulated to: x_op one value per state (empty: the zero state),
  // u_op the input there.
  std::vector<double> x_op;
  double u_op = 0.0;
};

class StateFeedback : public Block {
 public:
  explicit StateFeedback(StateFeedbackOptions options, std::string name = "state_feedback");
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  const StateFeedbackOptions& options() const { return options_; }
  // k0, k1, ... (one per state, in the order of k), nbar, reference: an
  // LQR re-designed mid-run lands here gain by gain.
  std::vector<std::string> tunable_parameters() const override;
  double tunable_value(const std::string& key) const override;
  void tune(const std::string& key, double value) override;

 private:

  StateFeedbackOptions options_;
  std::size_t in_reference_ = 0;
};

}  // namespace bb::blocks
