#include "bb/blocks/sum.hpp"

#include "bb/block_api/parameter_error.hpp"

namespace bb::blocks {

Sum::Sum(const std::string& signs, std::size_t width, std::string name) : Block(std::move(name)) {
  if (signs.empty()) throw ParameterError("Sum '" + this->name() + "'", "signs", "is empty; use e.g. \"+-\"");
  for (char c : signs) {
    if (c != '+' && c != '-') {
      throw ParameterError("Sum '" + this->name() + "'", "signs",
                           "'" + signs + "' may hold only '+' and '-'");
    }
    declare_input("in" + std::to_string(signs_.size()), width);
    signs_.push_back(c == '+' ? 1.0 : -1.0);
  }
  declare_output("y", width);
}

void Sum::outputs(Context& /*ctx*/, const Inputs& u, const Outputs& y) {
  const Span<double> out = y[0];
  for (std::size_t i = 0; i < out.size(); ++i) {
    double acc = 0.0;
    for (std::size_t p = 0; p < signs_.size(); ++p) acc += signs_[p] * u[p][i];
    out[i] = acc;
  }
}

}  // namespace bb::blocks
