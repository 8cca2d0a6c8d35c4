#include "bb/cartpole_params.hpp"

#include <cmath>
#include <sstream>

#include "bb/errors.hpp"

namespace bb {

namespace {

const char* const kOwner = "CartPole";

// Physical ranges. Far outside them double-precision physics means nothing
// (M = 1e308: 1/M is nearly denormal and ODE's constraint solve breaks
// down); inside them every corner is tested to run (test_cartpole_params).
constexpr double kMinMass = 1e-6, kMaxMass = 1e6;      // kg
constexpr double kMinLength = 1e-4, kMaxLength = 1e3;  // m
constexpr double kMaxInertia = 1e6;                    // kg m^2
constexpr double kMaxFriction = 1e6;                   // N s/m
constexpr double kMaxGravity = 1e3;                    // m/s^2

std::string range(double lo, double hi, const char* unit) {
  std::ostringstream os;
  os << "a value in [" << lo << ", " << hi << "] " << unit;
  return os.str();
}

void require_range(const std::string& parameter, double value, double lo, double hi, const char* unit) {
  if (!(value >= lo && value <= hi)) throw ParameterError(kOwner, parameter, value, range(lo, hi, unit));
}

}  // namespace

double CartPoleOptions::max_force() const {
  // Generalized coordinates (x, phi): mass matrix [[M + m, -m l cos(phi)],
  // [-m l cos(phi), I + m l^2]], generalized force (F, 0) on the cart or
  // (F, -2 l cos(phi) F) at the tip, so |acceleration| <= F sqrt(1 + 4 l^2)
  // / lambda_min. lambda_min is smallest at cos(phi) = 1; det / lambda_max
  // computes it without cancellation when the masses are far apart.
  const CartPoleParams& p = params;
  const double a = p.M + p.m, c = p.I + p.m * p.l * p.l, b = p.m * p.l;
  const double det = p.M * (p.I + p.m * p.l * p.l) + p.m * p.I;
  const double lambda_max = 0.5 * (a + c + std::hypot(a - c, 2.0 * b));
  const double lambda_min = det / lambda_max;
  return divergence_bound * lambda_min / (dt * std::sqrt(1.0 + 4.0 * p.l * p.l));
}

void CartPoleParams::validate() const {
  require_range("M (cart mass, kg)", M, kMinMass, kMaxMass, "kg");
  require_range("m (pendulum mass, kg)", m, kMinMass, kMaxMass, "kg");
  require_range("b (cart friction, N s/m)", b, 0.0, kMaxFriction, "N s/m");
  require_range("l (pivot to centre of mass, m)", l, kMinLength, kMaxLength, "m");
  require_range("I (pendulum inertia, kg m^2)", I, 0.0, kMaxInertia, "kg m^2");
  require_range("g (gravity, m/s^2)", g, 0.0, kMaxGravity, "m/s^2");
}

void CartPoleOptions::validate() const {
  params.validate();
  const std::string owner = kOwner;
  if (!(force_limit > 0.0)) throw ParameterError(owner, "force_limit", force_limit, "> 0 (inf = none)");
  if (!(track_limit > 0.0)) throw ParameterError(owner, "track_limit", track_limit, "> 0 (inf = none)");
  if (!(phi_limit > 0.0)) throw ParameterError(owner, "phi_limit", phi_limit, "> 0 (inf = none)");
}

namespace {
Disturbance along_x(DisturbanceKind kind, const char* at, double time, double value, double duration) {
  Disturbance d;
  d.kind = kind;
  d.time = time;
  d.value = value;
  d.duration = duration;
  d.at = at;
  return d;
}
}  // namespace

Disturbance tip_impulse(double time, double value) {
  return along_x(DisturbanceKind::Impulse, "tip", time, value, std::numeric_limits<double>::infinity());
}
Disturbance cart_impulse(double time, double value) {
  return along_x(DisturbanceKind::Impulse, "cart", time, value, std::numeric_limits<double>::infinity());
}
Disturbance tip_force(double time, double value, double duration) {
  return along_x(DisturbanceKind::Force, "tip", time, value, duration);
}
Disturbance cart_force(double time, double value, double duration) {
  return along_x(DisturbanceKind::Force, "cart", time, value, duration);
}

}  // namespace bb
