// The cart-pole's numeric options, each defined once: its name (the
// keyword, the config key and, with '-' for '_', cartpole_sim's flag), its
// meaning, unit and accepted range, and where it lives in CartPoleOptions,
// whose member initializers are the defaults. The C++ checks, the
// bindings' keywords and docstrings, plant_defaults() / cartpole_schema(),
// blockbridge.models.CartPoleParams, the config's checks and cartpole_sim's
// flags are all made from this table.
#pragma once

#include <cstddef>
#include <limits>
#include <string>

#include "bb/presets/cartpole/cartpole_params.hpp"

namespace bb {

struct CartPoleField {
  const char* name;     // "M", "force_limit", "phi0"
  const char* meaning;  // "cart mass"
  const char* unit;     // "kg"
  double min;           // accepted range: [min, max], or (min, max] when min_open
  bool min_open;
  double max;
  // One of the physical parameters (CartPoleParams); else an option.
  bool physical;
  // Checked by the plant shell, not by this table's range (dt, the
  // initial state: finite and within divergence_bound).
  bool shell_checked;
  const char* note;  // more for the docstring; "" none
  double& (*field)(CartPoleOptions&);

  // Reads the field (`field` is only ever read through the const_cast).
  double get(const CartPoleOptions& o) const { return field(const_cast<CartPoleOptions&>(o)); }
  double default_value() const { return get(CartPoleOptions{}); }
  bool contains(double v) const { return (min_open ? v > min : v >= min) && v <= max; }
  // "M (cart mass, kg)": how errors name it.
  std::string label() const;
  // "a value in [1e-06, 1e+06] kg", "a value > 0 m (inf: none)".
  std::string range_text() const;
  // "cart mass, kg" plus the note: the docstring and --help line.
  std::string doc() const;
};

// In the bindings' signature order: M, m, b, l, I, g, dt, force_limit,
// track_limit, phi_limit, x0, x_dot0, phi0, phi_dot0.
extern const CartPoleField kCartPoleFields[14];
constexpr std::size_t kCartPoleFieldCount = 14;

// The field named `name`; nullptr if none is.
const CartPoleField* find_cartpole_field(const std::string& name);

}  // namespace bb
