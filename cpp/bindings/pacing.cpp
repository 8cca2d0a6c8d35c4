#include "pacing.hpp"

#include <pybind11/pybind11.h>

#include <optional>

#include "bb/block_api/interrupt.hpp"

namespace bbpy {

namespace {
struct GiveUp {
  bool (*give_up)(const void*);
  const void* context;
};
bool interrupted_or_given_up(const void* p) {
  const auto& g = *static_cast<const GiveUp*>(p);
  return bb::interrupt_requested() || (g.give_up != nullptr && g.give_up(g.context));
}
}  // namespace

bool sleep_until_interruptible(bb::PacingClock::time_point deadline, bool (*give_up)(const void*),
                               const void* context) {
  std::optional<pybind11::gil_scoped_release> release;
  if (PyGILState_Check() != 0) release.emplace();
  const GiveUp g{give_up, context};
  return bb::sleep_until_sliced(deadline, interrupted_or_given_up, &g);
}

bool sleep_without_gil(bb::PacingClock::time_point deadline, const void* /*context*/) {
  return sleep_until_interruptible(deadline);
}

}  // namespace bbpy
