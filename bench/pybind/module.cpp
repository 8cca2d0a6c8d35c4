// blockbridge_bench: the floors bench/*.py measure blockbridge against. A
// development module, built by CMake with BB_BUILD_BENCH and never shipped, so
// the wheel's blockbridge._core carries no benchmark-only code.
#include <pybind11/pybind11.h>

#include "bench_module.hpp"

PYBIND11_MODULE(blockbridge_bench, m) {
  m.doc() = "Benchmark floors for bench/*.py (development only; not in the wheel).";
  // Its functions take and return blockbridge._core's types (CartPole, Block):
  // pybind11 shares them between the modules once _core has registered them.
  pybind11::module_::import("blockbridge._core");
  bbbench::bind_ode_floors(m);
  bbbench::bind_transport_floors(m);
}
