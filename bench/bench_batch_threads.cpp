// The batch's 2-thread speed-up without Python: N cart-pole + C++
// StateFeedback engines in a bb::Batch on 1 and 2 threads, beside the bare
// floor (the same N plants in lockstep, LQR inline, each thread its
// contiguous share) with no synchronisation and with a spin barrier after
// every step (what lockstep itself costs on this machine). On a shared
// machine a lone timing means little: each figure is the median of ratios
// of runs made back to back.
//
//     bench_batch_threads [rounds] [--fragmented]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bb/block_api/batch.hpp"
#include "bb/block_api/denormals.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/presets/cartpole/cartpole.hpp"

namespace {
// --fragmented: the copies are built between other allocations, every other
// one freed before the run, as Python's heap is (bb.Batch from Python).
bool g_fragmented = false;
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

// fallen: the copy starts past phi_limit and stops at its first step.
std::unique_ptr<Copy> make_copy(std::size_t i, bool fallen = false) {
  auto c = std::make_unique<Copy>();
  bb::CartPoleOptions options = plant_options(i);
  if (fallen) options.initial.phi = 2.0;
  auto& plant = c->d.emplace<bb::CartPole>(options);
  bb::blocks::StateFeedbackOptions so;
  so.k.assign(std::begin(kK), std::end(kK));
  auto& sf = c->d.emplace<bb::blocks::StateFeedback>(so);
  for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) c->d.connect(plant, s, sf, s);
  c->d.connect(sf, "force", plant, "force");
  c->engine = std::make_unique<bb::Engine>(c->d);
  c->engine->clear_log_channels();
  return c;
}

// ns per plant-step of the copies that run; with stopped_half, the first
// half of the copies (the calling thread's at the start) stop at once.
double batch_ns(std::size_t n, std::size_t threads, std::int64_t steps, bool stopped_half = false) {
  std::vector<std::unique_ptr<Copy>> copies;
  std::vector<bb::Engine*> engines;
  static std::vector<std::vector<char>> others;  // what else the heap holds, kept to the end
  unsigned seed = 12345;
  for (std::size_t i = 0; i < n; ++i) {
    for (int j = 0; g_fragmented && j < 40; ++j) {
      seed = seed * 1103515245u + 12345u;
      others.emplace_back(16 + (seed >> 16) % 600, 'x');
    }
    copies.push_back(make_copy(i, stopped_half && i < n / 2));
    engines.push_back(copies.back()->engine.get());
  }
  for (std::size_t j = 0; g_fragmented && j < others.size(); j += 2) std::vector<char>().swap(others[j]);
  bb::Batch batch(engines, threads);
  const auto t0 = Clock::now();
  batch.run_steps(steps);
  const std::size_t running = stopped_half ? n - n / 2 : n;
  return std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(running * steps) * 1e9;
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
  int rounds = 15;
  for (int a = 1; a < argc; ++a) {
    if (std::string(argv[a]) == "--fragmented") {
      g_fragmented = true;
    } else {
      rounds = std::atoi(argv[a]);
    }
  }
  std::printf("2-thread speed-up over 1, median of %d paired runs (1 and 2 threads back to back), cart-pole + C++ "
              "StateFeedback, %s heap\n", rounds, g_fragmented ? "a fragmented" : "a fresh");
  for (std::size_t n : {64u, 256u, 1024u}) {
    const std::int64_t steps = std::max<std::int64_t>(100, 100000 / static_cast<std::int64_t>(n));
    std::vector<double> f, fb, b, f1s, b1s, h;
    for (int r = 0; r < rounds; ++r) {
      const double f1 = floor_ns(n, 1, steps), f2 = floor_ns(n, 2, steps), f2b = floor_ns(n, 2, steps, true);
      const double b1 = batch_ns(n, 1, steps), b2 = batch_ns(n, 2, steps);
      f.push_back(f1 / f2), fb.push_back(f1 / f2b), b.push_back(b1 / b2), f1s.push_back(f1), b1s.push_back(b1);
      h.push_back(batch_ns(n, 1, steps, true) / batch_ns(n, 2, steps, true));
    }
    const auto med = [](std::vector<double> v) { std::sort(v.begin(), v.end()); return v[v.size() / 2]; };
    std::printf("N=%5zu  floor %.2fx  floor + a spin barrier a step %.2fx  batch %.2fx  batch, its first half stopped %.2fx"
                "  (1 thread: batch %.2fx the floor)\n", n, med(f), med(fb), med(b), med(h), med(b1s) / med(f1s));
  }
}
