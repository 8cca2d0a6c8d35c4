// Error types. Every message names what was wrong and where.
#pragma once

#include <stdexcept>
#include <string>

namespace bb {

// A parameter outside its valid range: names the owner, the parameter, the
// value and what was expected.
class ParameterError : public std::invalid_argument {
 public:
  ParameterError(const std::string& owner, const std::string& parameter,
                 double value, const std::string& expected);
  ParameterError(const std::string& owner, const std::string& parameter,
                 const std::string& message);
};

// The diagram's structure is wrong: widths, names, unconnected inputs,
// algebraic loops, sample times that do not fit the base step.
class DiagramError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// A block callback failed during a run. Thrown with the original exception
// nested (std::throw_with_nested), so callers can recover its type.
class BlockError : public std::runtime_error {
 public:
  BlockError(std::string block, std::string callback, double time,
             const std::string& what);
  const std::string& block() const { return block_; }
  const std::string& callback() const { return callback_; }
  double time() const { return time_; }

 private:
  std::string block_;
  std::string callback_;
  double time_;
};

// A signal that must be finite was not (e.g. NaN force on a plant input).
class NonFiniteSignalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A mechanism description (URDF) that cannot be simulated: names the file,
// the link or joint, and why.
class UrdfError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Throws ParameterError unless value > 0 (and finite).
void require_positive(const std::string& owner, const std::string& parameter, double value);
// Throws ParameterError unless value >= 0 (and finite).
void require_non_negative(const std::string& owner, const std::string& parameter, double value);
// Throws ParameterError unless value is finite.
void require_finite(const std::string& owner, const std::string& parameter, double value);

}  // namespace bb
