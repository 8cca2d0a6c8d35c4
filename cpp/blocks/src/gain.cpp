#include "bb/blocks/gain.hpp"

#include "bb/block_api/parameter_error.hpp"

namespace bb::blocks {

Gain::Gain(double k, std::size_t width, std::string name) : Block(std::move(name)), k_(k) {
  require_finite("Gain '" + this->name() + "'", "k", k_);
  declare_input("u", width);
  declare_output("y", width);
}

void Gain::outputs(Context& /*ctx*/, const Inputs& u, const Outputs& y) {
  for (std::size_t i = 0; i < u[0].size(); ++i) y[0][i] = k_ * u[0][i];
}

}  // namespace bb::blocks
