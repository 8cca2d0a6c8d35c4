// The batch's 2-thread speed-up without Python: N cart-pole + C++
// StateFeedback engines in a bb::Batch on 1 and 2 threads, beside the bare
// floor (the same N plants in lockstep, LQR inline, each thread its
// contiguous share) with no synchronisation and with a spin barrier after
// every step (what lockstep itself costs on this machine). On a shared
// machine a lone timing means little: each figure is the median of ratios
// of runs made back to back.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include "bb/batch.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/cartpole.hpp"
#include "bb/denormals.hpp"
#include "bb/engine.hpp"

namespace {
using Clock = std::chrono::steady_clock;
constexpr double kK[4] = {-70.7107, -37.8345, 105.5298, 20.9238};

bb::CartPoleOptions plant_options(std::size_t i) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.05 + 1e-4 * static_cast<double>(i);
  o.substeps = 1;
  return o;
}

struct Copy {
  bb::Diagram d;
  std::unique_ptr<bb::Engine> engine;
};

std::unique_ptr<Copy> make_copy(std::size_t i) {
  auto c = std::make_unique<Copy>();
  auto& plant = c->d.emplace<bb::CartPole>(plant_options(i));
  bb::blocks::StateFeedbackOptions so;
  so.k.assign(std::begin(kK), std::end(kK));
  auto& sf = c->d.emplace<bb::blocks::StateFeedback>(so);
  for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) c->d.connect(plant, s, sf, s);
  c->d.connect(sf, "force", plant, "force");
  c->engine = std::make_unique<bb::Engine>(c->d);
  c->engine->clear_log_channels();
  return c;
}

double batch_ns(std::size_t n, std::size_t threads, std::int64_t steps) {
  std::vector<std::unique_ptr<Copy>> copies;
  std::vector<bb::Engine*> engines;
  for (std::size_t i = 0; i < n; ++i) {
    copies.push_back(make_copy(i));
    engines.push_back(copies.back()->engine.get());
  }
  bb::Batch batch(engines, threads);
  const auto t0 = Clock::now();
  batch.run_steps(steps);
  return std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(n * steps) * 1e9;
}

double floor_ns(std::size_t n, std::size_t threads, std::int64_t steps, bool barrier = false) {
  std::atomic<std::int64_t> arrived{0};
  std::vector<std::unique_ptr<bb::CartPole>> plants;
  for (std::size_t i = 0; i < n; ++i) plants.push_back(std::make_unique<bb::CartPole>(plant_options(i)));
  const auto share = [&](std::size_t w) {
    bb::ScopedFlushDenormals flush;
    const std::size_t chunk = (n + threads - 1) / threads;
    const std::size_t begin = std::min(n, w * chunk), end = std::min(n, begin + chunk);
    for (std::int64_t k = 0; k < steps; ++k) {
      for (std::size_t p = begin; p < end; ++p) {
        const bb::CartPoleState s = plants[p]->state();
        plants[p]->step(-(kK[0] * s.x + kK[1] * s.x_dot + kK[2] * s.phi + kK[3] * s.phi_dot));
      }
      if (barrier) {
        arrived.fetch_add(1);
        while (arrived.load() < static_cast<std::int64_t>(threads) * (k + 1)) std::this_thread::yield();
      }
    }
  };
  const auto t0 = Clock::now();
  std::vector<std::thread> others;
  for (std::size_t w = 1; w < threads; ++w) others.emplace_back(share, w);
  share(0);
  for (std::thread& t : others) t.join();
  return std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(n * steps) * 1e9;
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::atoi(argv[1]) : 15;
  std::printf("2-thread speed-up over 1, median of %d paired runs (1 and 2 threads back to back), cart-pole + C++ StateFeedback\n", rounds);
  for (std::size_t n : {64u, 256u, 1024u}) {
    const std::int64_t steps = std::max<std::int64_t>(100, 100000 / static_cast<std::int64_t>(n));
    std::vector<double> f, fb, b, f1s, b1s;
    for (int r = 0; r < rounds; ++r) {
      const double f1 = floor_ns(n, 1, steps), f2 = floor_ns(n, 2, steps), f2b = floor_ns(n, 2, steps, true);
      const double b1 = batch_ns(n, 1, steps), b2 = batch_ns(n, 2, steps);
      f.push_back(f1 / f2), fb.push_back(f1 / f2b), b.push_back(b1 / b2), f1s.push_back(f1), b1s.push_back(b1);
    }
    const auto med = [](std::vector<double> v) { std::sort(v.begin(), v.end()); return v[v.size() / 2]; };
    std::printf("N=%5zu  floor %.2fx  floor + a spin barrier a step %.2fx  batch %.2fx   (1 thread: batch %.2fx the floor)\n", n,
                med(f), med(fb), med(b), med(b1s) / med(f1s));
  }
}
