// UrdfError: a mechanism description that cannot be simulated.
#pragma once

#include <stdexcept>

namespace bb {

// A mechanism description (URDF) that cannot be simulated: names the file,
// the link or joint, and why.
class UrdfError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace bb
