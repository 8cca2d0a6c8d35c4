// The step loop allocates nothing: counted at malloc, over a whole closed loop.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "../../bench/alloc_counter.hpp"
#include "bb/block_api/batch.hpp"
#include "bb/block_api/batch_thread_choice.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/blocks/low_pass.hpp"
#include "bb/blocks/rate_limiter.hpp"
#include "bb/blocks/pid.hpp"
#include "bb/plant_shell/plant_shell.hpp"
#include "bb/presets/cartpole/cartpole.hpp"

namespace {
// plant -> PID -> low-pass -> plant, with sensor noise and a disturbance.
struct ClosedLoop {
  bb::Diagram d;
  std::unique_ptr<bb::Engine> engine;
  ClosedLoop() {
    bb::CartPoleOptions o;
    o.initial.phi = 0.1;
    o.sensors[2].noise_std = 1e-3;
    o.disturbances.push_back(bb::tip_impulse(0.5, 0.1));
    auto& plant = d.emplace<bb::CartPole>(o);
    bb::blocks::PidOptions po;
    po.kp = 100;
    po.kd = 20;
    auto& pid = d.emplace<bb::blocks::Pid>(po);
    auto& lpf = d.emplace<bb::blocks::LowPass>(bb::blocks::LowPassOptions{});
    d.connect(plant, "phi", pid, "phi");
    d.connect(pid, "force", lpf, "u");
    d.connect(lpf, "y", plant, "force");
    engine = std::make_unique<bb::Engine>(d);
    engine->log_output(plant, "phi");
    engine->log_probe(plant, "force_applied");
  }
};
}  // namespace

TEST(NoAllocation, StreamingAndDecimatedLogsAllocateNothingPerStep) {
  ClosedLoop loop;
  const std::string path =
      (std::filesystem::temp_directory_path() / ("bb_no_alloc_" + std::to_string(::getpid()) + ".csv")).string();
  bb::CsvFileSink sink(path);
  loop.engine->set_log_sink(&sink);
  loop.engine->set_log_every(3);
  loop.engine->run_steps(10);  // warm-up
  const std::size_t a0 = bbbench::allocation_count();
  loop.engine->run_steps(100);
  const std::size_t a1 = bbbench::allocation_count();
  // Far past one chunk (1 MiB = 43690 rows of 3 values): chunks are written during the run.
  loop.engine->run_steps(300100);
  const std::size_t a2 = bbbench::allocation_count();
  std::remove(path.c_str());
  EXPECT_EQ(loop.engine->log().total_rows(), 100034u);
  EXPECT_EQ(a2 - a1, a1 - a0) << "the step loop allocated " << (a2 - a1) - (a1 - a0) << " times";
}

TEST(NoAllocation, ClosedLoopStepsAllocateNothing) {
  bb::Diagram d;
  bb::CartPoleOptions o;
  o.initial.phi = 0.1;
  o.sensors[2].noise_std = 1e-3;
  o.disturbances.push_back(bb::tip_impulse(0.5, 0.1));
  auto& plant = d.emplace<bb::CartPole>(o);
  bb::blocks::PidOptions po;
  po.kp = 100;
  po.kd = 20;
  auto& pid = d.emplace<bb::blocks::Pid>(po);
  auto& lpf = d.emplace<bb::blocks::LowPass>(bb::blocks::LowPassOptions{});
  bb::blocks::RateLimiterOptions ro;
  ro.rising = 2000.0;  // N/s: the loop stays balanced, so the run goes its full length
  ro.falling = 2000.0;
  auto& rate = d.emplace<bb::blocks::RateLimiter>(ro);
  d.connect(plant, "phi", pid, "phi");
  d.connect(pid, "force", lpf, "u");
  d.connect(lpf, "y", rate, "u");
  d.connect(rate, "y", plant, "force");
  bb::Engine engine(d);
  engine.log_output(plant, "phi");
  engine.log_probe(plant, "force_applied");
  engine.run_steps(10);  // warm-up: ODE sizes its step arena on the first step
  const std::size_t a0 = bbbench::allocation_count();
  engine.run_steps(100);
  const std::size_t a1 = bbbench::allocation_count();
  engine.run_steps(20100);
  const std::size_t a2 = bbbench::allocation_count();
  // Per-run set-up (log storage, initialize) is the same for both runs.
  EXPECT_EQ(a2 - a1, a1 - a0) << "the step loop allocated " << (a2 - a1) - (a1 - a0) << " times in 20000 steps";
}

namespace {
// What a viewer does between two steps: every 500th step a gain and a cutoff
// change and the tip is kicked (blockbridge.view's LiveLink calls these).
class Tinkerer : public bb::StepMonitor {
 public:
  Tinkerer(bb::Block& pid, bb::Block& lpf, bb::PlantShell& plant) : pid_(pid), lpf_(lpf), plant_(plant) {}
  bool after_step(std::int64_t step, double /*t*/) override {
    if (step % 500 != 0) return false;
    const double up = (step / 500) % 2 == 0 ? 1.0 : -1.0;
    pid_.tune("kp", 100.0 + up);
    lpf_.tune("cutoff_hz", 10.0 + up);
    plant_.kick("tip", 0.01 * up, {1.0, 0.0, 0.0});
    return false;
  }

 private:
  bb::Block& pid_;
  bb::Block& lpf_;
  bb::PlantShell& plant_;
};
}  // namespace

TEST(NoAllocation, TuningAndKickingBetweenStepsAllocateNothing) {
  ClosedLoop loop;
  const auto& blocks = loop.d.blocks();
  auto& plant = dynamic_cast<bb::PlantShell&>(*blocks[0]);
  Tinkerer tinkerer(*blocks[1], *blocks[2], plant);
  loop.engine->run_steps(10, &tinkerer);  // warm-up
  const std::size_t a0 = bbbench::allocation_count();
  loop.engine->run_steps(1001, &tinkerer);
  const std::size_t a1 = bbbench::allocation_count();
  loop.engine->run_steps(20001, &tinkerer);  // 40 changes of each kind instead of 2
  const std::size_t a2 = bbbench::allocation_count();
  EXPECT_EQ(a2 - a1, a1 - a0) << "tune/kick allocated " << (a2 - a1) - (a1 - a0) << " times in 38 more changes";
}

namespace {
// A vectorized block in C++: a PD on the angle for every copy of the batch.
class VectorGain : public bb::VectorizedStage {
 public:
  explicit VectorGain(bb::Batch*& batch, std::size_t n) : batch_(batch), n_(n) {}
  void initialize() override {}
  void step(std::int64_t /*k*/, double /*t*/) override {
    const double* phi = batch_->input_array(0, 0);
    const double* phi_dot = batch_->input_array(0, 1);
    double* force = batch_->output_array(0, 0);
    for (std::size_t i = 0; i < n_; ++i) force[i] = -(105.53 * phi[i] + 20.92 * phi_dot[i]);
  }
  void terminate() override {}

 private:
  bb::Batch*& batch_;
  std::size_t n_;
};
}  // namespace

TEST(NoAllocation, ABatchOnTwoThreadsAllocatesNothingPerStep) {
  constexpr std::size_t n = 6;
  std::vector<std::unique_ptr<bb::Diagram>> diagrams;
  std::vector<std::unique_ptr<bb::Engine>> engines;
  std::vector<bb::Engine*> raw;
  std::vector<bb::BatchSlot*> slots;
  for (std::size_t i = 0; i < n; ++i) {
    diagrams.push_back(std::make_unique<bb::Diagram>());
    bb::CartPoleOptions o;
    o.initial.phi = 0.01 * static_cast<double>(i + 1);
    auto& plant = diagrams.back()->emplace<bb::CartPole>(o);
    auto& slot = diagrams.back()->emplace<bb::BatchSlot>("gain", std::vector<bb::SlotPort>{{"phi", 1, true}, {"phi_dot", 1, true}},
                                                         std::vector<bb::SlotPort>{{"force", 1, true}},
                                                         bb::SampleTime{});
    diagrams.back()->connect(plant, "phi", slot, "phi");
    diagrams.back()->connect(plant, "phi_dot", slot, "phi_dot");
    diagrams.back()->connect(slot, "force", plant, "force");
    engines.push_back(std::make_unique<bb::Engine>(*diagrams.back()));
    engines.back()->log_output(plant, "phi");
    raw.push_back(engines.back().get());
    slots.push_back(&slot);
  }
  bb::Batch* batch_ptr = nullptr;
  VectorGain gain(batch_ptr, n);
  bb::Batch batch(raw, 2);
  batch_ptr = &batch;
  batch.add_stage(slots, &gain);
  batch.start(20000);
  // warm-up: past the thread choice's first timing of one thread and of two
  // (its windows count passes: 2 a step here), where the worker first steps
  batch.advance(2 * bb::BatchThreadChoice::kWindow);
  const std::size_t a0 = bbbench::allocation_count();
  batch.advance(100);
  const std::size_t a1 = bbbench::allocation_count();
  batch.advance(10000);
  const std::size_t a2 = bbbench::allocation_count();
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(batch.active()[i], 1) << "copy " << i << " stopped";
  batch.finish();
  EXPECT_EQ(a2 - a1, a1 - a0) << "a batch step allocated: " << (a1 - a0) << " in 100 steps, " << (a2 - a1)
                              << " in 10000";
}
