#include "bb/presets/rotary_pendulum/rotary_pendulum_params.hpp"

#include <limits>
#include <sstream>
#include <string>

#include "bb/block_api/parameter_error.hpp"

namespace bb {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The QUBE-Servo 2's values (Quanser's rotary pendulum workbook). The ranges
// are physical: far outside them double-precision physics means nothing.
const std::array<RotaryPendulumParameter, kRotaryPendulumParameterCount> kSchema = {{
    {"Rm", "motor armature resistance", "ohm", 1e-3, 1e3, 8.4, &RotaryPendulumParams::Rm},
    {"km", "motor back-emf constant (= torque constant)", "N m/A", 1e-4, 10.0, 0.042, &RotaryPendulumParams::km},
    {"mr", "rotary arm mass", "kg", 1e-4, 100.0, 0.095, &RotaryPendulumParams::mr},
    {"Lr", "rotary arm length, motor axis to pendulum pivot", "m", 1e-3, 10.0, 0.085, &RotaryPendulumParams::Lr},
    {"Dr", "arm viscous damping", "N m s/rad", 0.0, 10.0, 0.0015, &RotaryPendulumParams::Dr},
    {"mp", "pendulum mass", "kg", 1e-4, 100.0, 0.024, &RotaryPendulumParams::mp},
    {"Lp", "pendulum length, pivot to far end", "m", 1e-3, 10.0, 0.129, &RotaryPendulumParams::Lp},
    {"Dp", "pendulum viscous damping", "N m s/rad", 0.0, 10.0, 0.0005, &RotaryPendulumParams::Dp},
    {"g", "gravity", "m/s^2", 0.0, 1e3, 9.81, &RotaryPendulumParams::g},
    {"voltage_limit", "|voltage| is clamped to this (inf: no clamp)", "V", 1e-3, kInf, 10.0,
     &RotaryPendulumParams::voltage_limit},
}};

}  // namespace

const std::array<RotaryPendulumParameter, kRotaryPendulumParameterCount>& rotary_pendulum_schema() { return kSchema; }

RotaryPendulumParams::RotaryPendulumParams() {
  for (const RotaryPendulumParameter& p : kSchema) this->*p.field = p.default_value;
}

void RotaryPendulumParams::validate() const {
  for (const RotaryPendulumParameter& p : kSchema) {
    const double value = this->*p.field;
    if (!(value >= p.lower && value <= p.upper)) {
      std::ostringstream expected;
      expected << "a value in [" << p.lower << ", " << p.upper << "] " << p.unit;
      throw ParameterError("RotaryPendulum", std::string(p.name) + " (" + p.meaning + ", " + p.unit + ")", value,
                           expected.str());
    }
  }
}

}  // namespace bb
