#include "bb/presets/rotary_pendulum/rotary_pendulum.hpp"

#include <utility>

#include "bb/block_api/parameter_error.hpp"
#include "bb/multibody/urdf_loader.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum_urdf.hpp"

namespace bb {

const std::array<const char*, 4> kRotaryPendulumState = {"theta", "alpha", "theta_dot", "alpha_dot"};

namespace {

// The multibody plant's options for the preset's: its URDF, the motor, the
// state layout and names, the alpha stop, the "tip".
MultibodyPlantOptions multibody_options(const RotaryPendulumOptions& o, const std::string& urdf) {
  if (!(o.alpha_limit > 0.0)) throw ParameterError("RotaryPendulum", "alpha_limit", o.alpha_limit, "> 0 (inf = none)");
  MultibodyPlantOptions m;
  m.shell.dt = o.dt;
  m.shell.substeps = o.substeps;
  m.shell.sensors.assign(o.sensors.begin(), o.sensors.end());
  m.shell.seed = o.seed;
  m.shell.disturbances = o.disturbances;
  m.shell.divergence_bound = o.divergence_bound;
  m.shell.stops.push_back(StopBound{1, -o.alpha_limit, o.alpha_limit, "alpha"});
  DcMotor motor;
  motor.km = o.params.km;
  motor.rm = o.params.Rm;
  motor.voltage_limit = o.params.voltage_limit;
  m.actuators = std::vector<ActuatorSpec>{ActuatorSpec{"theta", kRotaryPendulumInput, motor.voltage_limit, motor}};
  m.q0 = {{"theta", o.initial[0]}, {"alpha", o.initial[1]}};
  m.qd0 = {{"theta", o.initial[2]}, {"alpha", o.initial[3]}};
  m.gravity = {0.0, 0.0, -o.params.g};
  m.layout = {StateValue{"theta", false, kRotaryPendulumState[0]}, StateValue{"alpha", false, kRotaryPendulumState[1]},
              StateValue{"theta", true, kRotaryPendulumState[2]}, StateValue{"alpha", true, kRotaryPendulumState[3]}};
  m.places = {NamedPlace{"tip", "pendulum", {0.0, 0.0, o.params.Lp}}};
  m.description = urdf;
  return m;
}

}  // namespace

RotaryPendulum::RotaryPendulum(const RotaryPendulumOptions& options, std::string name)
    : RotaryPendulum(rotary_pendulum_urdf(options.params), options, std::move(name)) {}

RotaryPendulum::RotaryPendulum(const std::string& urdf, const RotaryPendulumOptions& options, std::string name)
    : MultibodyPlant(load_urdf(urdf), multibody_options(options, urdf), std::move(name)), preset_(options) {}

}  // namespace bb
