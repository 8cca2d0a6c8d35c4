// The rotary inverted pendulum (Quanser QUBE-Servo 2) as a plant: the
// generated URDF (rotary_pendulum_urdf.hpp) on the generic ODE multibody
// plant, a DC motor on theta.
//
// Ports: input "voltage" (V, clamped to +-voltage_limit; the motor's torque
// km (V - km theta_dot) / Rm is recomputed every sub-step); outputs
// "theta", "alpha" (rad), "theta_dot", "alpha_dot" (rad/s), the state in
// that order; probe "voltage_applied". alpha is continuous across +-pi
// (hanging down is alpha = +-pi, never wrapped). Places for disturbances:
// the links "arm" and "pendulum", and "tip", the pendulum's far end.
// Sign convention: rotary_pendulum_params.hpp.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "bb/multibody/multibody_plant.hpp"
#include "bb/plant_shell/disturbance.hpp"
#include "bb/plant_shell/plant_signals.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum_params.hpp"

namespace bb {

// The preset's options; their defaults are the only ones (bb.RotaryPendulum
// takes its keywords' defaults from here).
struct RotaryPendulumOptions {
  RotaryPendulumParams params;
  double dt = 1e-3;  // plant period, s
  // ODE steps per plant period. Its integrator is first order: over a
  // hanging swing of 0.3 rad for 1 s (test_rotary_pendulum) the plant is
  // 7e-4 rad off the rigid-body equations at 1 sub-step and 1.7e-4 at 4.
  int substeps = 4;
  // Stop when |alpha| exceeds this: pi/2, the pendulum has fallen to
  // horizontal. inf: never (a swing-up starts hanging, at alpha = pi).
  double alpha_limit = M_PI / 2.0;
  std::array<double, 4> initial{};       // theta, alpha, theta_dot, alpha_dot
  std::array<SensorModel, 4> sensors{};  // same order
  std::uint64_t seed = 0;
  std::vector<Disturbance> disturbances;
  double divergence_bound = 1e6;  // see PlantShellOptions
};

// The state names, in state order, and the input's.
extern const std::array<const char*, 4> kRotaryPendulumState;
constexpr const char* kRotaryPendulumInput = "voltage";

class RotaryPendulum : public MultibodyPlant {
 public:
  // Validates the parameters and the options (ParameterError naming the
  // first that is wrong).
  explicit RotaryPendulum(const RotaryPendulumOptions& options, std::string name = "plant");

  const RotaryPendulumOptions& preset_options() const { return preset_; }

 private:
  RotaryPendulum(const std::string& urdf, const RotaryPendulumOptions& options, std::string name);

  RotaryPendulumOptions preset_;
};

}  // namespace bb
