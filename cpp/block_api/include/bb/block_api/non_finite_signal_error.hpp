// NonFiniteSignalError: a signal that must be finite was not.
#pragma once

#include <stdexcept>

namespace bb {

// A signal that must be finite was not (e.g. NaN force on a plant input).
class NonFiniteSignalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace bb
