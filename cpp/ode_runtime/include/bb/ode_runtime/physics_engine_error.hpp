// The error ODE's own checks raise through blockbridge's handlers.
#pragma once

#include <stdexcept>

namespace bb {

// ODE reported an internal error (its error or debug handler fired). ODE
// never aborts the process: the step that raised it is abandoned and the
// plant rebuilds its ODE world before it steps again (see CartPole).
class PhysicsEngineError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace bb
