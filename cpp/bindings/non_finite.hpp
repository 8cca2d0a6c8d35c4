// The check every block written outside C++ gets after its outputs: a NaN or
// inf is caught where it is made (naming block, port and time), not blocks
// downstream.
#pragma once

#include "bb/block_api/block.hpp"
#include "bb/block_api/context.hpp"

namespace bbpy {

// Throws bb::NonFiniteSignalError if any value `block` wrote to `y` is NaN or inf.
void check_outputs_finite(const bb::Block& block, const bb::Context& ctx, const bb::Outputs& y);

}  // namespace bbpy
