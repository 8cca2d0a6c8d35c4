// The rotary inverted pendulum (Furuta), as Quanser's QUBE-Servo 2: its
// physical parameters, defined once in a table (name, meaning, unit, range,
// default) from which the struct's defaults, its validation, the Python
// keywords and their docstrings are all made.
//
// The mechanism: a DC motor turns the arm (theta, about the vertical motor
// axis); at the arm's tip, Lr from the axis, the pendulum swings (alpha,
// about the arm's long axis). State [theta, alpha, theta_dot, alpha_dot],
// input the motor voltage.
//
// Sign convention (the workbook's linear model, with its signs):
// - theta > 0 turns the arm counterclockwise seen from above (a right-hand
//   turn about the upward motor axis); a positive voltage drives theta > 0.
// - alpha = 0 is the pendulum upright; alpha > 0 is a right-hand turn about
//   the arm's long axis pointing out of the motor, which leans the pendulum
//   back, against the way a positive theta moves the arm's tip. So a
//   positive voltage first drives alpha > 0 too: B = [0, 0, +49.73, +49.15]
//   and A[2][1] = +149.28, A[3][1] = +261.61 at the defaults.
#pragma once

#include <array>
#include <cstddef>

namespace bb {

struct RotaryPendulumParams {
  double Rm;             // motor armature resistance, ohm
  double km;             // motor back-emf / torque constant, N m/A (= V s/rad)
  double mr;             // rotary arm mass, kg
  double Lr;             // rotary arm length (motor axis to pendulum pivot), m
  double Dr;             // arm viscous damping, N m s/rad
  double mp;             // pendulum mass, kg
  double Lp;             // pendulum length (pivot to far end), m
  double Dp;             // pendulum viscous damping, N m s/rad
  double g;              // gravity, m/s^2
  double voltage_limit;  // |voltage| clamp, V

  // The schema's defaults (the QUBE-Servo 2's).
  RotaryPendulumParams();

  // The arm is a uniform rod centred on the motor axis: its inertia about
  // that axis, kg m^2.
  double Jr() const { return mr * Lr * Lr / 12.0; }
  // The pendulum is a uniform rod: its inertia about its centre of mass,
  // perpendicular to it, kg m^2.
  double Jp() const { return mp * Lp * Lp / 12.0; }

  // Throws ParameterError naming the first parameter outside its range.
  void validate() const;
};

// One row of the schema.
struct RotaryPendulumParameter {
  const char* name;     // the keyword, e.g. "Rm"
  const char* meaning;  // e.g. "motor armature resistance"
  const char* unit;     // e.g. "ohm"
  double lower;         // valid range, inclusive; inside it the plant runs
  double upper;
  double default_value;
  double RotaryPendulumParams::*field;
};

constexpr std::size_t kRotaryPendulumParameterCount = 10;

// The schema, in keyword order.
const std::array<RotaryPendulumParameter, kRotaryPendulumParameterCount>& rotary_pendulum_schema();

}  // namespace bb
