#include "bb/block_api/parameter_error.hpp"

#include <cmath>
#include <sstream>

namespace bb {

namespace {
std::string parameter_message(const std::string& owner, const std::string& parameter, double value,
                              const std::string& expected) {
  std::ostringstream os;
  os << owner << ": parameter '" << parameter << "' = " << value << " is invalid: expected "
     << expected;
  return os.str();
}
}  // namespace

ParameterError::ParameterError(const std::string& owner, const std::string& parameter, double value,
                               const std::string& expected)
    : std::invalid_argument(parameter_message(owner, parameter, value, expected)) {}

ParameterError::ParameterError(const std::string& owner, const std::string& parameter,
                               const std::string& message)
    : std::invalid_argument(owner + ": parameter '" + parameter + "': " + message) {}

void require_positive(const std::string& owner, const std::string& parameter, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw ParameterError(owner, parameter, value, "a finite value > 0");
  }
}

void require_non_negative(const std::string& owner, const std::string& parameter, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw ParameterError(owner, parameter, value, "a finite value >= 0");
  }
}

void require_finite(const std::string& owner, const std::string& parameter, double value) {
  if (!std::isfinite(value)) throw ParameterError(owner, parameter, value, "a finite value");
}

}  // namespace bb
