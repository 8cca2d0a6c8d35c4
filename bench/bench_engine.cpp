// ns/step of the bare ODE cart-pole step and of closed loops through the
// engine, as ratios to the bare step; heap allocations per step; and the
// step cost as a balanced state decays, with and without flushing
// subnormals.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <vector>

#include "alloc_counter.hpp"
#include "bb/block_api/denormals.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/blocks/low_pass.hpp"
#include "bb/blocks/pid.hpp"
#include "bb/blocks/saturation.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/presets/cartpole/cartpole.hpp"

namespace {
using Clock = std::chrono::steady_clock;

constexpr double kK[4] = {-70.7107, -37.8345, 105.5298, 20.9238};

double lqr_force(const bb::CartPoleState& s) {
  return -(kK[0] * s.x + kK[1] * s.x_dot + kK[2] * s.phi + kK[3] * s.phi_dot);
}

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// One ODE step per plant step: these loops measure the overhead over the
// physics step (bench_substeps.py measures accuracy against sub-steps).
bb::CartPoleOptions plant_options() {
  bb::CartPoleOptions o;
  o.initial.phi = 0.1;
  o.substeps = 1;
  return o;
}

// (a) the floor: plant.step() in a plain loop, LQR inline.
double bare_step_ns(std::int64_t steps) {
  bb::CartPole plant(plant_options());
  bb::ScopedFlushDenormals flush;
  const auto t0 = Clock::now();
  for (std::int64_t k = 0; k < steps; ++k) plant.step(lqr_force(plant.state()));
  return seconds_since(t0) / static_cast<double>(steps) * 1e9;
}

struct Loop {
  bb::Diagram d;
  std::unique_ptr<bb::Engine> engine;
};

// (b) plant -> PID -> plant, or (c) plant -> PID -> low-pass -> saturation -> plant.
std::unique_ptr<Loop> pid_loop(bool with_filter_and_saturation) {
  auto loop = std::make_unique<Loop>();
  auto& plant = loop->d.emplace<bb::CartPole>(plant_options());
  bb::blocks::PidOptions po;
  po.kp = 100;
  po.ki = 10;
  po.kd = 20;
  auto& pid = loop->d.emplace<bb::blocks::Pid>(po);
  loop->d.connect(plant, "phi", pid, "phi");
  if (with_filter_and_saturation) {
    bb::blocks::LowPassOptions lo;
    lo.cutoff_hz = 20;
    auto& lpf = loop->d.emplace<bb::blocks::LowPass>(lo);
    auto& sat = loop->d.emplace<bb::blocks::Saturation>(-500.0, 500.0);
    loop->d.connect(pid, "force", lpf, "u");
    loop->d.connect(lpf, "y", sat, "u");
    loop->d.connect(sat, "y", plant, "force");
  } else {
    loop->d.connect(pid, "force", plant, "force");
  }
  loop->engine = std::make_unique<bb::Engine>(loop->d);
  return loop;
}

double engine_step_ns(bb::Engine& engine, std::int64_t steps) {
  const auto t0 = Clock::now();
  engine.run_steps(steps);
  return seconds_since(t0) / static_cast<double>(steps) * 1e9;
}

// Allocations per step: the difference between a long and a short run
// cancels the per-run set-up (log reservation).
double allocations_per_step(bb::Engine& engine) {
  const std::size_t a0 = bbbench::allocation_count();
  engine.run_steps(1000);
  const std::size_t a1 = bbbench::allocation_count();
  engine.run_steps(101000);
  const std::size_t a2 = bbbench::allocation_count();
  return (static_cast<double>(a2 - a1) - static_cast<double>(a1 - a0)) / 100000.0;
}

// ns/step over the first and last tenth of a long balanced LQR run.
void decay_profile(std::int64_t steps, bool flush) {
  bb::CartPole plant(plant_options());
  bb::ScopedFlushDenormals guard(flush);
  const std::int64_t chunk = steps / 10;
  std::vector<double> ns;
  for (int c = 0; c < 10; ++c) {
    const auto t0 = Clock::now();
    for (std::int64_t k = 0; k < chunk; ++k) plant.step(lqr_force(plant.state()));
    ns.push_back(seconds_since(t0) / static_cast<double>(chunk) * 1e9);
  }
  std::printf("  flush subnormals %-3s: first tenth %6.0f ns/step, last tenth %6.0f ns/step (x%.2f); |phi| at end %.3g\n",
              flush ? "on" : "off", ns.front(), ns.back(), ns.back() / ns.front(), std::fabs(plant.state().phi));
}
}  // namespace

int main(int argc, char** argv) {
  const std::int64_t steps = argc > 1 ? std::atoll(argv[1]) : 1000000;
  const int repeats = 5;
  auto b = pid_loop(false);
  auto c = pid_loop(true);
  std::vector<double> ta, tb, tc;
  for (int r = 0; r < repeats; ++r) {  // interleaved, so drift in machine load hits all alike
    ta.push_back(bare_step_ns(steps));
    tb.push_back(engine_step_ns(*b->engine, steps));
    tc.push_back(engine_step_ns(*c->engine, steps));
  }
  const double a = median(ta);
  std::printf("blockbridge engine benchmark: %lld steps per run, median of %d runs\n",
              static_cast<long long>(steps), repeats);
  std::printf("  (a) bare ODE cart-pole step          %7.0f ns/step   1.00x (floor)\n", a);
  std::printf("  (b) plant + C++ PID (engine)         %7.0f ns/step   %.2fx\n", median(tb), median(tb) / a);
  std::printf("  (c) plant + PID + low-pass + sat     %7.0f ns/step   %.2fx\n", median(tc), median(tc) / a);
  std::printf("heap allocations per step: (b) %.4f  (c) %.4f\n", allocations_per_step(*b->engine),
              allocations_per_step(*c->engine));
  std::printf("balanced LQR run of %lld steps, step cost as the state decays:\n", static_cast<long long>(steps));
  decay_profile(steps, true);
  decay_profile(steps, false);
  return 0;
}
