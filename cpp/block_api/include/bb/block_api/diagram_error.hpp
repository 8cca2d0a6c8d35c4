// DiagramError: a diagram whose structure cannot run.
#pragma once

#include <stdexcept>

namespace bb {

// The diagram's structure is wrong: widths, names, unconnected inputs,
// algebraic loops, sample times that do not fit the base step.
class DiagramError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

}  // namespace bb
