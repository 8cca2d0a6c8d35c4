// Scheduled disturbances: a force or an impulse at a point of a named link
// (or of a place the plant names, such as the cart-pole's "tip"), and the
// loads the shell hands to the physics for one plant step.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <string>

namespace bb {

enum class DisturbanceKind {
  Impulse,  // value in N s, applied over the base step that holds `time`
  Force,    // value in N from `time` for `duration` seconds
};

struct Disturbance {
  DisturbanceKind kind = DisturbanceKind::Impulse;
  double time = 0.0;
  double value = 0.0;  // N s or N, along `direction`
  double duration = std::numeric_limits<double>::infinity();  // forces only
  // A link of the plant, or a place it names (PlantShell::resolve_place).
  std::string at;
  // Offset from that place (a link's place is its frame origin), in the
  // link's own frame, m.
  std::array<double, 3> offset{0.0, 0.0, 0.0};
  // Direction of the force in the world frame (normalized by the shell).
  std::array<double, 3> direction{1.0, 0.0, 0.0};
};

// A point of one of the physics' links: what a disturbance's `at` resolves to.
struct Place {
  std::size_t link = 0;                  // the physics' own link index
  std::array<double, 3> point{0.0, 0.0, 0.0};  // in the link's frame, m
};

// A force to apply during one plant step: `force` (world frame, N) at
// `point` (in link `link`'s frame).
struct Load {
  std::size_t link = 0;
  std::array<double, 3> point{0.0, 0.0, 0.0};
  std::array<double, 3> force{0.0, 0.0, 0.0};
};

}  // namespace bb
