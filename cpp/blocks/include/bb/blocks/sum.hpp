// Sum: y = s_0 u_0 + s_1 u_1 + ..., with signs given as a string like "+-+".
// Inputs are named in0, in1, ...
#pragma once

#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bb::blocks {

class Sum : public Block {
 public:
  explicit Sum(const std::string& signs, std::size_t width = 1, std::string name = "sum");
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  const std::vector<double>& signs() const { return signs_; }  // +1 or -1 per input

 private:
  std::vector<double> signs_;
};

}  // namespace bb::blocks
