#include "bb/presets/cartpole/cartpole_schema.hpp"

#include <cmath>
#include <sstream>

#include "bb/plant_shell/plant_shell.hpp"

namespace bb {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

// Physical ranges: far outside them double-precision physics means nothing
// (M = 1e308: 1/M is nearly denormal and ODE's constraint solve breaks
// down); inside them every corner is tested to run (test_cartpole_params).
const CartPoleField kCartPoleFields[kCartPoleFieldCount] = {
    {"M", "cart mass", "kg", 1e-6, false, 1e6, true, false, "",
     [](CartPoleOptions& o) -> double& { return o.params.M; }},
    {"m", "pendulum mass", "kg", 1e-6, false, 1e6, true, false, "",
     [](CartPoleOptions& o) -> double& { return o.params.m; }},
    {"b", "cart viscous friction", "N/(m/s)", 0.0, false, 1e6, true, false, "",
     [](CartPoleOptions& o) -> double& { return o.params.b; }},
    {"l", "pivot to pendulum centre of mass", "m", 1e-4, false, 1e3, true, false, "the tip is 2 l from the pivot",
     [](CartPoleOptions& o) -> double& { return o.params.l; }},
    {"I", "pendulum inertia about its centre of mass", "kg m^2", 0.0, false, 1e6, true, false, "",
     [](CartPoleOptions& o) -> double& { return o.params.I; }},
    {"g", "gravity", "m/s^2", 0.0, false, 1e3, true, false, "",
     [](CartPoleOptions& o) -> double& { return o.params.g; }},
    {"dt", "plant period", "s", PlantShellOptions::kMinDt, false, PlantShellOptions::kMaxDt, false, true,
     "one physics advance per hit; a whole multiple of the simulation's dt",
     [](CartPoleOptions& o) -> double& { return o.dt; }},
    {"force_limit", "|force| is clamped to this", "N", 0.0, true, kInf, false, false, "inf: no clamp",
     [](CartPoleOptions& o) -> double& { return o.force_limit; }},
    {"track_limit", "the run stops (a stop condition) once |x| exceeds this", "m", 0.0, true, kInf, false, false,
     "inf: never", [](CartPoleOptions& o) -> double& { return o.track_limit; }},
    {"phi_limit", "the run stops once |phi| exceeds this", "rad", 0.0, true, kInf, false, false, "inf: never",
     [](CartPoleOptions& o) -> double& { return o.phi_limit; }},
    {"x0", "initial cart position", "m", -kInf, false, kInf, false, true, "",
     [](CartPoleOptions& o) -> double& { return o.initial.x; }},
    {"x_dot0", "initial cart velocity", "m/s", -kInf, false, kInf, false, true, "",
     [](CartPoleOptions& o) -> double& { return o.initial.x_dot; }},
    {"phi0", "initial angle", "rad", -kInf, false, kInf, false, true, "0 upright, > 0 leaning towards -x",
     [](CartPoleOptions& o) -> double& { return o.initial.phi; }},
    {"phi_dot0", "initial angular velocity", "rad/s", -kInf, false, kInf, false, true, "",
     [](CartPoleOptions& o) -> double& { return o.initial.phi_dot; }},
};

std::string CartPoleField::label() const { return std::string(name) + " (" + meaning + ", " + unit + ")"; }

std::string CartPoleField::range_text() const {
  std::ostringstream os;
  if (std::isinf(min) && std::isinf(max)) {
    os << "a finite value within +-divergence_bound";
  } else if (std::isinf(max)) {
    os << "a value " << (min_open ? "> " : ">= ") << min << " " << unit << " (inf: none)";
  } else {
    os << "a value in " << (min_open ? "(" : "[") << min << ", " << max << "] " << unit;
  }
  return os.str();
}

std::string CartPoleField::doc() const {
  std::string text = std::string(meaning) + ", " + unit;
  if (*note != '\0') text += " (" + std::string(note) + ")";
  return text;
}

const CartPoleField* find_cartpole_field(const std::string& name) {
  for (const CartPoleField& f : kCartPoleFields) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

}  // namespace bb
