// The bare ODE floors for bench/*.py: bb::CartPole::step() in a C++ loop
// with the tutorials' LQR inline, no engine, no Python between steps.
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "bb/block_api/denormals.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/presets/cartpole/cartpole.hpp"
#include "bench_module.hpp"

namespace bbbench {

namespace py = pybind11;

void bind_ode_floors(py::module_& m) {
  m.def(
      "bare_ode_steps",
      [](bb::CartPole& plant, std::int64_t steps) {
        // The floor for benchmarks: plant.step() in a C++ loop, LQR inline.
        py::gil_scoped_release release;
        bb::ScopedFlushDenormals flush;
        const double k[4] = {-70.7107, -37.8345, 105.5298, 20.9238};
        const auto t0 = std::chrono::steady_clock::now();
        for (std::int64_t i = 0; i < steps; ++i) {
          const bb::CartPoleState s = plant.state();
          plant.step(-(k[0] * s.x + k[1] * s.x_dot + k[2] * s.phi + k[3] * s.phi_dot));
        }
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      },
      py::arg("plant"), py::arg("steps"), "Seconds for `steps` bare plant steps (benchmark floor).");

  m.def(
      "bare_ode_lockstep",
      [](const std::vector<bb::CartPole*>& plants, std::int64_t steps, std::size_t threads) {
        // The batch's floor: N worlds in lockstep (one step of each in turn,
        // as bb.Batch steps its copies), plant.step() in a C++ loop, LQR
        // inline. With threads > 1 each thread takes a contiguous share of
        // the worlds (as bb.Batch does) and runs it with no synchronisation
        // at all between steps: the most those threads can give.
        if (threads < 1) throw bb::ParameterError("bare_ode_lockstep", "threads", 0.0, ">= 1");
        py::gil_scoped_release release;
        const auto share = [&](std::size_t w) {
          bb::ScopedFlushDenormals flush;
          const double k[4] = {-70.7107, -37.8345, 105.5298, 20.9238};
          const std::size_t chunk = (plants.size() + threads - 1) / threads;
          const std::size_t begin = std::min(plants.size(), w * chunk);
          const std::size_t end = std::min(plants.size(), begin + chunk);
          for (std::int64_t i = 0; i < steps; ++i) {
            for (std::size_t p = begin; p < end; ++p) {
              const bb::CartPoleState s = plants[p]->state();
              plants[p]->step(-(k[0] * s.x + k[1] * s.x_dot + k[2] * s.phi + k[3] * s.phi_dot));
            }
          }
        };
        const auto t0 = std::chrono::steady_clock::now();
        std::vector<std::thread> others;
        for (std::size_t w = 1; w < threads; ++w) others.emplace_back(share, w);
        share(0);
        for (std::thread& t : others) t.join();
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      },
      py::arg("plants"), py::arg("steps"), py::arg("threads") = 1,
      "Seconds for `steps` lockstep steps of every plant, on `threads` threads (benchmark floor).");
}

}  // namespace bbbench
