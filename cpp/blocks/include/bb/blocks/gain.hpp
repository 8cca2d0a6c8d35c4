// Gain: y = k * u, element-wise.
#pragma once

#include <string>

#include "bb/block_api/block.hpp"

namespace bb::blocks {

class Gain : public Block {
 public:
  Gain(double k, std::size_t width = 1, std::string name = "gain");
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  double k() const { return k_; }

 private:
  double k_;
};

}  // namespace bb::blocks
