#include "non_finite.hpp"

#include <cmath>
#include <cstdio>

#include "bb/block_api/non_finite_signal_error.hpp"

namespace bbpy {

namespace {
[[noreturn]] void report_non_finite(const bb::Block& block, const bb::Context& ctx, std::size_t port, double value) {
  char msg[256];
  std::snprintf(msg, sizeof msg, "block '%s' wrote %g to output '%s' at t = %.6g s; outputs must be finite",
                block.name().c_str(), value, block.output_ports()[port].name.c_str(), ctx.time());
  throw bb::NonFiniteSignalError(msg);
}
}  // namespace

void check_outputs_finite(const bb::Block& block, const bb::Context& ctx, const bb::Outputs& y) {
  for (std::size_t p = 0; p < y.size(); ++p) {
    for (double v : y[p]) {
      if (!std::isfinite(v)) report_non_finite(block, ctx, p, v);
    }
  }
}

}  // namespace bbpy
