// bb::Pacer and its parts (bb/block_api/pacer.hpp): the factor bounds, the
// sliced wait's interrupt, and a paced run. No timing is asserted beyond a
// lower bound that a correct pacer cannot miss (it sleeps to each deadline).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "bb/block_api/engine.hpp"
#include "bb/block_api/interrupt.hpp"
#include "bb/block_api/pacer.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "recording_block.hpp"

namespace {

using bbtest::Journal;
using bbtest::RecordingBlock;
using Clock = bb::PacingClock;

TEST(Pacer, FactorBoundsAreInclusiveAndZeroMeansUnpaced) {
  for (double ok : {0.0, bb::kRealtimeMin, 1.0, bb::kRealtimeMax}) {
    EXPECT_NO_THROW(bb::check_realtime_factor("run", ok)) << ok;
  }
  for (double bad : {1e-9, bb::kRealtimeMin * 0.999, bb::kRealtimeMax * 1.001, -1.0,
                     std::numeric_limits<double>::infinity(), std::nan("")}) {
    EXPECT_THROW(bb::check_realtime_factor("run", bad), bb::ParameterError) << bad;
  }
  try {
    bb::check_realtime_factor("run", 1e-9);
    FAIL() << "no ParameterError";
  } catch (const bb::ParameterError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("run: parameter 'realtime'"), std::string::npos) << what;
    EXPECT_NE(what.find("between 0.001 and 1000"), std::string::npos) << what;
  }
  EXPECT_TRUE(bb::realtime_factor_in_range(bb::kRealtimeMin));
  EXPECT_FALSE(bb::realtime_factor_in_range(0.0));
}

TEST(Pacer, APacerNeedsAFactorWithinTheBounds) {
  bb::PacingStats stats;
  EXPECT_THROW(bb::Pacer("--realtime", 0.0, 0.01, stats), bb::ParameterError);
  EXPECT_THROW(bb::Pacer("--realtime", 1e-9, 0.01, stats), bb::ParameterError);
  EXPECT_THROW(bb::Pacer("--realtime", 2e3, 0.01, stats), bb::ParameterError);
  EXPECT_NO_THROW(bb::Pacer("--realtime", 1.0, 0.01, stats));
}

struct Countdown {
  int calls = 0;
  int interrupt_at = 0;  // the call that says "interrupted"
};
bool count_down(const void* p) {
  auto& c = *const_cast<Countdown*>(static_cast<const Countdown*>(p));
  return ++c.calls >= c.interrupt_at;
}

TEST(Pacer, ASlicedWaitEndsWhenTheCallbackSaysInterrupted) {
  // An hour away: only the callback can end this wait (ctest's timeout would otherwise).
  Countdown c;
  c.interrupt_at = 3;
  EXPECT_FALSE(bb::sleep_until_sliced(Clock::now() + std::chrono::hours(1), count_down, &c));
  EXPECT_EQ(c.calls, 3);  // asked before each slice: two slices slept, the third never started
}

TEST(Pacer, ASlicedWaitReachesItsDeadlineWhenNotInterrupted) {
  Countdown never;
  never.interrupt_at = std::numeric_limits<int>::max();
  const auto deadline = Clock::now() + std::chrono::milliseconds(30);
  EXPECT_TRUE(bb::sleep_until_sliced(deadline, count_down, &never));
  EXPECT_GE(Clock::now(), deadline);
  EXPECT_GE(never.calls, 1);
}

TEST(Pacer, TheDefaultWaitGivesUpOnTheProcessInterrupt) {
  bb::request_interrupt();
  const bool slept = bb::sleep_until_unless_interrupted(Clock::now() + std::chrono::hours(1), nullptr);
  bb::clear_interrupt();
  EXPECT_FALSE(slept);
}

TEST(Pacer, APacedRunTakesAtLeastItsSimulatedSpanOverTheFactor) {
  Journal journal;
  bb::Diagram d;
  d.emplace<RecordingBlock>("src", journal, RecordingBlock::Spec{false});
  const double dt = 0.01, factor = 2.0;
  const std::int64_t steps = 20;
  bb::Engine engine(d, {dt});
  bb::PacingStats stats;
  const auto start = Clock::now();
  bb::Pacer pacer("--realtime", factor, dt, stats);
  bb::clear_interrupt();
  const bb::RunResult r = engine.run_steps(steps, &pacer);
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_EQ(r.kind, bb::StopKind::Completed);
  EXPECT_EQ(r.steps, steps);
  // The last step (t = (steps - 1) dt) is held until (t + dt) / factor.
  EXPECT_GE(wall, static_cast<double>(steps) * dt / factor);
  EXPECT_TRUE(stats.started);
  EXPECT_DOUBLE_EQ(stats.t_last, static_cast<double>(steps) * dt);
}

struct GivesUpAt {
  int calls = 0;
  int give_up_at = 0;
};
bool sleep_or_give_up(Clock::time_point /*deadline*/, const void* p) {
  auto& g = *const_cast<GivesUpAt*>(static_cast<const GivesUpAt*>(p));
  return ++g.calls < g.give_up_at;  // "slept" (without sleeping) until the give_up_at-th wait
}

TEST(Pacer, AWaitThatGivesUpEndsTheRunAsInterruptedAfterAWholeStep) {
  Journal journal;
  bb::Diagram d;
  d.emplace<RecordingBlock>("src", journal, RecordingBlock::Spec{false});
  // Slow enough that every step waits: the 4th wait gives up.
  bb::Engine engine(d, {0.1});
  bb::PacingStats stats;
  GivesUpAt g;
  g.give_up_at = 4;
  bb::Pacer pacer("--realtime", bb::kRealtimeMin, 0.1, stats, sleep_or_give_up, &g);
  const bb::RunResult r = engine.run_steps(100, &pacer);
  EXPECT_EQ(r.kind, bb::StopKind::Interrupted);
  EXPECT_EQ(r.steps, 4);
  EXPECT_EQ(bbtest::callbacks_of(journal, "src").back(), "terminate@3");
}

}  // namespace
