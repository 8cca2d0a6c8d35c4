// ParameterError: a value outside its valid range, and the checks that throw it.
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

// Throws ParameterError unless value > 0 (and finite).
void require_positive(const std::string& owner, const std::string& parameter, double value);
// Throws ParameterError unless value >= 0 (and finite).
void require_non_negative(const std::string& owner, const std::string& parameter, double value);
// Throws ParameterError unless value is finite.
void require_finite(const std::string& owner, const std::string& parameter, double value);

}  // namespace bb
