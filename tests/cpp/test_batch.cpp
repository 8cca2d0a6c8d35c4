// bb::Batch: each copy's log is its single run's, whatever the thread count;
// a copy that throws or stops is masked and the others go on.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "bb/block_api/batch.hpp"
#include "bb/block_api/batch_shares.hpp"
#include "bb/block_api/batch_thread_choice.hpp"
#include "bb/block_api/block_error.hpp"
#include "bb/block_api/diagram.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/block_api/interrupt.hpp"

namespace {

// x[k+1] = x[k] + dt (u - x^3 / 3): output x, no feedthrough; throws at `fail_at`, stops beyond `stop_above`.
class Integrator : public bb::Block {
 public:
  Integrator(double x0, std::int64_t fail_at = -1, double stop_above = 1e9)
      : bb::Block("plant"), x0_(x0), fail_at_(fail_at), stop_above_(stop_above) {
    declare_input("u", 1, false);
    declare_output("x", 1);
  }
  void initialize(bb::Context& /*ctx*/) override { x_ = x0_; }
  void outputs(bb::Context& /*ctx*/, const bb::Inputs& /*u*/, const bb::Outputs& y) override { y[0][0] = x_; }
  void update(bb::Context& ctx, const bb::Inputs& u) override {
    if (ctx.step() == fail_at_) throw std::domain_error("integrator failed");
    x_ += ctx.base_dt() * (u[0][0] - x_ * x_ * x_ / 3.0);
    if (std::abs(x_) > stop_above_) ctx.request_stop("x too large");
  }

 private:
  double x0_, x_ = 0.0;
  std::int64_t fail_at_;
  double stop_above_;
};

// The single run's controller: u = sin(x) - 0.5 x.
class Law : public bb::Block {
 public:
  Law() : bb::Block("law") {
    declare_input("x", 1);
    declare_output("u", 1);
  }
  void outputs(bb::Context& /*ctx*/, const bb::Inputs& u, const bb::Outputs& y) override {
    y[0][0] = std::sin(u[0][0]) - 0.5 * u[0][0];
  }
};

// In each copy: counts its calls; at step `interrupt_at` of its update it
// raises the process's interrupt request, as Ctrl-C's handler does.
class Probe : public bb::Block {
 public:
  explicit Probe(std::int64_t interrupt_at) : bb::Block("probe"), interrupt_at_(interrupt_at) {
    declare_input("x", 1);
  }
  void initialize(bb::Context& /*ctx*/) override { last_outputs = -1, terminated = 0; }
  void outputs(bb::Context& ctx, const bb::Inputs& /*u*/, const bb::Outputs& /*y*/) override {
    last_outputs = ctx.step();
  }
  void update(bb::Context& ctx, const bb::Inputs& /*u*/) override {
    if (ctx.step() == interrupt_at_) bb::request_interrupt();
  }
  void terminate(bb::Context& /*ctx*/) override { ++terminated; }
  std::int64_t last_outputs = -1;
  int terminated = 0;

 private:
  std::int64_t interrupt_at_;
};

// The same law for every copy at once, on the batch's (N, 1) arrays.
class VectorLaw : public bb::VectorizedStage {
 public:
  VectorLaw(bb::Batch& batch, std::size_t n) : batch_(batch), n_(n) {}
  void initialize() override {}
  void step(std::int64_t /*k*/, double /*t*/) override {
    const double* x = batch_.input_array(0, 0);
    double* u = batch_.output_array(0, 0);
    for (std::size_t i = 0; i < n_; ++i) u[i] = std::sin(x[i]) - 0.5 * x[i];
  }
  void terminate() override {}

 private:
  bb::Batch& batch_;
  std::size_t n_;
};

struct Copy {
  bb::Diagram diagram;
  std::unique_ptr<bb::Engine> engine;
  bb::BatchSlot* slot = nullptr;
};

std::unique_ptr<Copy> batch_copy(double x0, std::int64_t fail_at = -1, double stop_above = 1e9) {
  auto c = std::make_unique<Copy>();
  auto& plant = c->diagram.emplace<Integrator>(x0, fail_at, stop_above);
  auto& slot = c->diagram.emplace<bb::BatchSlot>("law", std::vector<bb::SlotPort>{{"x", 1, true}},
                                                 std::vector<bb::SlotPort>{{"u", 1, true}}, bb::SampleTime{});
  c->diagram.connect(plant, "x", slot, "x");
  c->diagram.connect(slot, "u", plant, "u");
  c->engine = std::make_unique<bb::Engine>(c->diagram, bb::EngineOptions{0.01, true});
  c->engine->log_output(plant, "x");
  c->slot = &slot;
  return c;
}

std::vector<double> single_run(double x0, std::int64_t steps) {
  bb::Diagram d;
  auto& plant = d.emplace<Integrator>(x0);
  auto& law = d.emplace<Law>();
  d.connect(plant, "x", law, "x");
  d.connect(law, "u", plant, "u");
  bb::Engine e(d, bb::EngineOptions{0.01, true});
  e.log_output(plant, "x");
  e.run_steps(steps);
  return e.take_log_data();
}

struct Fixture {
  explicit Fixture(std::size_t n, std::size_t threads, std::int64_t fail_copy = -1, std::int64_t stop_copy = -1) {
    std::vector<bb::Engine*> engines;
    std::vector<bb::BatchSlot*> slots;
    for (std::size_t i = 0; i < n; ++i) {
      const auto id = static_cast<std::int64_t>(i);
      copies.push_back(batch_copy(0.1 + 0.3 * static_cast<double>(i), id == fail_copy ? 7 : -1,
                                  id == stop_copy ? 0.1 : 1e9));
      engines.push_back(copies.back()->engine.get());
      slots.push_back(copies.back()->slot);
    }
    batch = std::make_unique<bb::Batch>(engines, threads);
    law = std::make_unique<VectorLaw>(*batch, n);
    batch->add_stage(slots, law.get());
  }
  std::vector<std::unique_ptr<Copy>> copies;
  std::unique_ptr<bb::Batch> batch;
  std::unique_ptr<VectorLaw> law;
};

TEST(Batch, EachCopyIsItsSingleRunBitForBitWhateverTheThreads) {
  const std::size_t n = 7;
  for (std::size_t threads : {1, 2, 3}) {
    Fixture f(n, threads);
    const auto results = f.batch->run_steps(200);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(results[i].run.kind, bb::StopKind::Completed);
      EXPECT_EQ(f.copies[i]->engine->take_log_data(), single_run(0.1 + 0.3 * static_cast<double>(i), 200))
          << "copy " << i << ", threads " << threads;
    }
  }
}

TEST(Batch, ACopyThatThrowsOrStopsIsMaskedAndTheOthersGoOn) {
  Fixture f(4, 2, /*fail_copy=*/1, /*stop_copy=*/3);
  const auto results = f.batch->run_steps(100);
  EXPECT_EQ(results[0].run.kind, bb::StopKind::Completed);
  EXPECT_EQ(results[1].run.kind, bb::StopKind::Error);
  ASSERT_TRUE(results[1].error);
  EXPECT_EQ(results[1].run.steps, 7);  // steps 0 .. 6 completed
  EXPECT_EQ(results[3].run.kind, bb::StopKind::StopRequested);
  EXPECT_EQ(results[3].run.reason, "x too large");
  EXPECT_EQ(results[3].run.steps, 1);
  EXPECT_EQ(f.copies[2]->engine->take_log_data(), single_run(0.7, 100));
  try {
    std::rethrow_exception(results[1].error);
  } catch (const bb::BlockError& e) {
    EXPECT_NE(std::string(e.what()).find("integrator failed"), std::string::npos);
  }
}

TEST(Batch, ObserveHoldsBeforeTheStageAndAdvanceResumesThere) {
  // start, then observe + advance(1) per step, is the same run as run_steps
  Fixture whole(3, 1);
  whole.batch->run_steps(50);
  Fixture pieces(3, 2);
  pieces.batch->start(50);
  for (int k = 0; k < 50; ++k) {
    pieces.batch->observe();
    if (k == 0) {
      EXPECT_EQ(pieces.batch->input_array(0, 0)[1], 0.4);  // copy 1's x at t = 0, gathered
    }
    pieces.batch->advance(1);
  }
  pieces.batch->finish();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(pieces.copies[i]->engine->take_log_data(), whole.copies[i]->engine->take_log_data());
  }
}

TEST(Batch, ThreadsThatWentToSleepBetweenStepsWakeForTheNext) {
  // Between steps the batch's threads spin a while, then sleep (a Gymnasium
  // loop holds the batch for as long as its policy takes): steps after
  // pauses far longer than the spin, and after none, are the same run.
  Fixture whole(5, 1);
  whole.batch->run_steps(40);
  Fixture paused(5, 3);
  paused.batch->start(40);
  for (int k = 0; k < 40; ++k) {
    if (k % 4 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(3));
    paused.batch->advance(1);
  }
  paused.batch->finish();
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(paused.copies[i]->engine->take_log_data(), whole.copies[i]->engine->take_log_data()) << "copy " << i;
  }
}

TEST(Batch, AnInterruptRequestEndsEveryCopyAfterItsStepAndTerminatesThem) {
  // A batch of C++ blocks only (no stage) and one with a stage: the request
  // copy 2 raises in its update of step 20 (while the batch walks the
  // copies) is read at the next step's pass, so every copy completes step
  // 21, the same steps, and nothing of step 22 runs.
  for (const bool with_stage : {false, true}) {
    for (const std::size_t threads : {std::size_t{1}, std::size_t{3}}) {
      std::vector<std::unique_ptr<bb::Diagram>> diagrams;
      std::vector<std::unique_ptr<bb::Engine>> engines;
      std::vector<Probe*> probes;
      std::vector<bb::BatchSlot*> slots;
      std::vector<bb::Engine*> raw;
      for (std::size_t i = 0; i < 4; ++i) {
        auto d = std::make_unique<bb::Diagram>();
        auto& plant = d->emplace<Integrator>(0.1 * static_cast<double>(i + 1));
        auto& probe = d->emplace<Probe>(i == 2 ? 20 : -1);
        if (with_stage) {
          auto& slot = d->emplace<bb::BatchSlot>("law", std::vector<bb::SlotPort>{{"x", 1, true}},
                                                 std::vector<bb::SlotPort>{{"u", 1, true}}, bb::SampleTime{});
          d->connect(plant, "x", slot, "x");
          d->connect(slot, "u", plant, "u");
          slots.push_back(&slot);
        } else {
          auto& law = d->emplace<Law>();
          d->connect(plant, "x", law, "x");
          d->connect(law, "u", plant, "u");
        }
        d->connect(plant, "x", probe, "x");
        engines.push_back(std::make_unique<bb::Engine>(*d, bb::EngineOptions{0.01, true}));
        engines.back()->log_output(plant, "x");
        raw.push_back(engines.back().get());
        probes.push_back(&probe);
        diagrams.push_back(std::move(d));
      }
      bb::clear_interrupt();
      bb::Batch batch(raw, threads);
      VectorLaw law(batch, 4);
      if (with_stage) batch.add_stage(slots, &law);
      const std::vector<bb::CopyResult> results = batch.run_steps(1000);
      EXPECT_TRUE(batch.interrupted());
      bb::clear_interrupt();
      for (std::size_t i = 0; i < 4; ++i) {
        SCOPED_TRACE(testing::Message() << "stage " << with_stage << ", threads " << threads << ", copy " << i);
        EXPECT_EQ(results[i].run.kind, bb::StopKind::Interrupted);
        EXPECT_EQ(results[i].run.steps, 22);  // steps 0 .. 21
        EXPECT_FALSE(results[i].error);
        EXPECT_EQ(probes[i]->terminated, 1);
        EXPECT_EQ(probes[i]->last_outputs, 21);
        EXPECT_EQ(engines[i]->log().rows(), 22U);
        const std::vector<double> ref = single_run(0.1 * static_cast<double>(i + 1), 22);
        std::vector<double> log = engines[i]->take_log_data();  // its storage, reserved for 1000 rows
        log.resize(ref.size());
        EXPECT_EQ(log, ref);
      }
    }
  }
}

}  // namespace

namespace {
// `jobs` jobs in which thread w takes cost[w] seconds per copy of its share.
void run_jobs(bb::BatchShares& shares, const std::vector<double>& cost, int jobs) {
  for (int j = 0; j < jobs; ++j) {
    for (std::size_t w = 0; w < shares.threads(); ++w) {
      shares.record(w, cost[w] * static_cast<double>(shares.end(w) - shares.begin(w)));
    }
    shares.after_job();
  }
}
}  // namespace

TEST(BatchShares, ASlowerThreadGivesCopiesToTheFasterUntilTheirTimesMatch) {
  bb::BatchShares shares(1024, 2);
  EXPECT_EQ(shares.end(0), 512u);
  run_jobs(shares, {2e-6, 1e-6}, 16 * 12);  // thread 0 takes twice as long a copy
  // equal time: n0 * 2 = n1 * 1 -> n0 = 1024 / 3
  EXPECT_NEAR(static_cast<double>(shares.end(0)), 1024.0 / 3.0, 2.0);
  EXPECT_EQ(shares.begin(0), 0u);
  EXPECT_EQ(shares.end(1), 1024u);
  EXPECT_EQ(shares.begin(1), shares.end(0));
}

TEST(BatchShares, EqualThreadsKeepEqualSharesAndEveryThreadKeepsACopy) {
  bb::BatchShares even(100, 3);
  run_jobs(even, {1e-6, 1e-6, 1e-6}, 16 * 5);
  EXPECT_EQ(even.end(0), 33u);
  EXPECT_EQ(even.end(1), 66u);
  bb::BatchShares lopsided(3, 3);
  run_jobs(lopsided, {1.0, 1e-9, 1.0}, 16 * 20);  // thread 1 all but free: still no thread left empty
  for (std::size_t w = 0; w < 3; ++w) EXPECT_EQ(lopsided.end(w) - lopsided.begin(w), 1u) << w;
}

namespace {
// Feeds `choice` jobs that take `parallel` s on all threads, `serial` s on
// one, for `jobs` jobs; returns how many ran on all threads.
int feed(bb::BatchThreadChoice& choice, double parallel, double serial, int jobs) {
  int on_all = 0;
  for (int j = 0; j < jobs; ++j) {
    const bool all = choice.parallel();
    on_all += all ? 1 : 0;
    choice.record(choice.timing() ? (all ? parallel : serial) : 0.0);
  }
  return on_all;
}
}  // namespace

TEST(BatchThreadChoice, WhereASecondThreadIsSlowerTheCallingThreadRunsEveryShare) {
  // 2 threads at 0.44x the speed of one: only short probes run on both (a
  // probe ends once it has lost), rarer as the choice holds.
  bb::BatchThreadChoice choice;
  const int first = feed(choice, 10e-6 / 0.44, 10e-6, 2 * bb::BatchThreadChoice::kWindow);
  EXPECT_GT(first, 0);
  EXPECT_LT(first, bb::BatchThreadChoice::kWindow);
  EXPECT_LT(feed(choice, 10e-6 / 0.44, 10e-6, 100000), 100000 / 200);
  // Barely faster (0.95x) is not worth a second core either.
  bb::BatchThreadChoice close;
  EXPECT_LT(feed(close, 0.95e-6, 1e-6, 100000), 100000 / 100);
}

TEST(BatchThreadChoice, WhereTwoThreadsAreFasterTheyStayAndALaterChangeIsFollowed) {
  bb::BatchThreadChoice choice;
  EXPECT_GT(feed(choice, 0.6e-3, 1e-3, 20000), 20000 * 95 / 100);
  // The machine gets loaded: two threads now lose, and the choice follows
  // within one exploit phase (8192 jobs at most).
  feed(choice, 3e-3, 1e-3, 20000);
  EXPECT_LT(feed(choice, 3e-3, 1e-3, 20000), 20000 / 100);
}

TEST(Batch, ResultsAreTheSameWhicheverWayTheThreadChoiceGoes) {
  // Long enough for several timing windows and exploit phases on 2 threads:
  // every copy's log equals its run on 1 thread, byte for byte.
  const std::int64_t steps = 3 * (2 * bb::BatchThreadChoice::kWindow + bb::BatchThreadChoice::kExploit);
  auto logs = [&](std::size_t threads) {
    Fixture f(8, threads);
    f.batch->run_steps(steps);
    std::vector<std::vector<double>> out;
    for (const auto& c : f.copies) out.push_back(c->engine->log().data());
    return out;
  };
  EXPECT_EQ(logs(1), logs(2));
}
