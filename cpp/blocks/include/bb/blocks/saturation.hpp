// Saturation: y = clamp(u, lower, upper), element-wise.
#pragma once

#include <string>

#include "bb/block_api/block.hpp"

namespace bb::blocks {

class Saturation : public Block {
 public:
  Saturation(double lower, double upper, std::size_t width = 1, std::string name = "saturation");
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  double lower() const { return lower_; }
  double upper() const { return upper_; }

 private:
  double lower_;
  double upper_;
};

}  // namespace bb::blocks
