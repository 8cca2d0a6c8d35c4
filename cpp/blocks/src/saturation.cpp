#include "bb/blocks/saturation.hpp"

#include <algorithm>
#include <cmath>

#include "bb/block_api/parameter_error.hpp"

namespace bb::blocks {

Saturation::Saturation(double lower, double upper, std::size_t width, std::string name)
    : Block(std::move(name)), lower_(lower), upper_(upper) {
  const std::string owner = "Saturation '" + this->name() + "'";
  if (std::isnan(lower_)) throw ParameterError(owner, "lower", lower_, "a number");
  if (!(lower_ <= upper_)) {
    throw ParameterError(owner, "upper", upper_, "upper >= lower (lower = " + std::to_string(lower_) + ")");
  }
  declare_input("u", width);
  declare_output("y", width);
}

void Saturation::outputs(Context& /*ctx*/, const Inputs& u, const Outputs& y) {
  for (std::size_t i = 0; i < u[0].size(); ++i) y[0][i] = std::clamp(u[0][i], lower_, upper_);
}

}  // namespace bb::blocks
