// Discrete two-degree-of-freedom PID in parallel form (Simulink's PID block, ISA form with
// setpoint weights b and c), with a filtered derivative and clamping anti-windup.
//
// With the block's period Ts, at each hit k:
//   e    = r - y              the integral's error (unweighted: the loop still removes offsets)
//   e_p  = b*r - y            the proportional term's error
//   e_d  = c*r - y            the derivative term's error
//   D[k] = (D[k-1] + kd*n*(e_d[k] - e_d[k-1])) / (1 + n*Ts)   backward-Euler filter of kd*n*s/(s+n)
//   v    = u_offset + kp*e_p[k] + I[k] + D[k]   (u_offset: the input at an operating point)
//   u    = clamp(v, u_min, u_max)                         the output
//   I[k+1] = I[k] + ki*Ts*e[k], unless v is past a limit and e pushes further past it
// On the first hit e_d[k-1] = e_d[k] (no derivative kick), D = 0, I = 0.
// b = c = 1 is the one-degree-of-freedom PID on e; c = 0 is derivative on measurement, which a
// cascade's inner loop needs: its reference comes from another controller and is not smooth
// (differentiating it turns every step of the outer loop into a force spike).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bb::blocks {

struct PidOptions {
  double kp = 0.0;
  double ki = 0.0;
  double kd = 0.0;
  double n = 100.0;  // derivative filter coefficient, rad/s
  double b = 1.0;    // setpoint weight of the proportional term
  double c = 1.0;    // setpoint weight of the derivative term (0: derivative on measurement)
  double u_min = -std::numeric_limits<double>::infinity();
  double u_max = std::numeric_limits<double>::infinity();
  double setpoint = 0.0;        // used when setpoint_input is false
  bool setpoint_input = false;  // adds an input port "setpoint"
  double sample_period = 0.0;   // 0: every base step
  double u_offset = 0.0;        // added to the output before the limits: the input at an operating point
  // The cart-pole loop's port names (phi in, force out), the defaults of
  // bb.blocks.PID too; name them for any other loop.
  std::string measurement_port = "phi";
  std::string output_port = "force";
};

class Pid : public Block {
 public:
  explicit Pid(const PidOptions& options, std::string name = "pid");
  void initialize(Context& ctx) override;
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  void update(Context& ctx, const Inputs& u) override;
  const PidOptions& options() const { return options_; }
  // kp, ki, kd, n, setpoint (the integral keeps its value: bumpless).
  std::vector<std::string> tunable_parameters() const override;
  double tunable_value(const std::string& key) const override;
  void tune(const std::string& key, double value) override;

 private:
  // Discrete state layout.
  enum : std::size_t { kIntegral, kDerivative, kPrevDerivativeError, kStarted, kStateSize };
  double setpoint(const Inputs& u) const;

  PidOptions options_;
  std::size_t in_measurement_ = 0;
  std::size_t in_setpoint_ = 0;
  // Values of the current hit, from outputs() to update().
  double e_ = 0.0;    // r - y, for the integral
  double e_d_ = 0.0;  // c*r - y, for the derivative
  double d_ = 0.0;
  double v_ = 0.0;
};

}  // namespace bb::blocks
