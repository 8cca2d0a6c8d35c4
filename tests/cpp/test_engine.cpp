#include <gtest/gtest.h>

#include <atomic>

#include "bb/block_api/block_error.hpp"
#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/block_api/interrupt.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "recording_block.hpp"

using bbtest::callbacks_of;
using bbtest::Journal;
using bbtest::RecordingBlock;
using Spec = RecordingBlock::Spec;

namespace {
// src (no input) -> mid (feedthrough) -> sink (feedthrough), inserted out of order.
struct Chain {
  Journal journal;
  bb::Diagram diagram;
  RecordingBlock* sink;
  RecordingBlock* mid;
  RecordingBlock* src;
  explicit Chain(Spec sink_spec = {}, Spec mid_spec = {}, Spec src_spec = {false}) {
    sink = &diagram.emplace<RecordingBlock>("sink", journal, sink_spec);
    mid = &diagram.emplace<RecordingBlock>("mid", journal, mid_spec);
    src = &diagram.emplace<RecordingBlock>("src", journal, src_spec);
    diagram.connect(*src, "y", *mid, "u");
    diagram.connect(*mid, "y", *sink, "u");
  }
};

// At a given step, either raises the process-wide interrupt (as a SIGINT
// handler would) or throws RunInterrupted (as a block waiting on a peer does).
class Interrupter : public bb::Block {
 public:
  enum class How { Request, Throw };
  Interrupter(std::int64_t at, How how) : bb::Block("interrupter"), at_(at), how_(how) { declare_output("y", 1); }
  void outputs(bb::Context& ctx, const bb::Inputs&, const bb::Outputs&) override {
    if (ctx.step() != at_) return;
    if (how_ == How::Throw) throw bb::RunInterrupted();
    bb::request_interrupt();
  }
  void terminate(bb::Context&) override { terminated = true; }
  bool terminated = false;

 private:
  std::int64_t at_;
  How how_;
};

// Requests a stop at a given step.
class Stopper : public bb::Block {
 public:
  explicit Stopper(std::int64_t at) : bb::Block("stopper"), at_(at) { declare_output("y", 1); }
  void outputs(bb::Context& ctx, const bb::Inputs&, const bb::Outputs&) override {
    if (ctx.step() == at_) ctx.request_stop("enough at step " + std::to_string(at_));
  }

 private:
  std::int64_t at_;
};
}  // namespace

TEST(Engine, CallOrderFollowsTheStepContract) {
  Chain c;
  bb::Engine engine(c.diagram, {0.1});
  const bb::RunResult r = engine.run_steps(2);
  EXPECT_EQ(r.kind, bb::StopKind::Completed);
  EXPECT_EQ(r.steps, 2);
  std::vector<std::string> seen;
  for (const auto& call : c.journal) seen.push_back(call.block + "." + call.callback + "@" + std::to_string(call.step));
  const std::vector<std::string> expected = {
      // initialize in diagram (insertion) order
      "sink.initialize@0", "mid.initialize@0", "src.initialize@0",
      // outputs in feedthrough order, then updates
      "src.outputs@0", "mid.outputs@0", "sink.outputs@0", "src.update@0", "mid.update@0", "sink.update@0",
      // the last step: no step follows, so last_step instead of update
      "src.outputs@1", "mid.outputs@1", "sink.outputs@1", "src.last_step@1", "mid.last_step@1", "sink.last_step@1",
      // terminate once each, reverse of initialize
      "src.terminate@1", "mid.terminate@1", "sink.terminate@1"};
  EXPECT_EQ(seen, expected);
}

TEST(Engine, AResumedRunMakesTheCallsOfOneRunOfBoth) {
  Chain c;
  bb::Engine engine(c.diagram, {0.1});
  engine.run_steps(2);
  c.journal.clear();
  const bb::RunResult r = engine.run_steps(2, nullptr, true);
  EXPECT_EQ(r.kind, bb::StopKind::Completed);
  EXPECT_EQ(r.steps, 2);
  EXPECT_DOUBLE_EQ(r.t_end, 0.3);
  std::vector<std::string> seen;
  for (const auto& call : c.journal) seen.push_back(call.block + "." + call.callback + "@" + std::to_string(call.step));
  const std::vector<std::string> expected = {
      // no initialize: the update the last run held, then steps 2 and 3
      "src.update@1", "mid.update@1", "sink.update@1",
      "src.outputs@2", "mid.outputs@2", "sink.outputs@2", "src.update@2", "mid.update@2", "sink.update@2",
      "src.outputs@3", "mid.outputs@3", "sink.outputs@3", "src.last_step@3", "mid.last_step@3", "sink.last_step@3",
      "src.terminate@3", "mid.terminate@3", "sink.terminate@3"};
  EXPECT_EQ(seen, expected);
}

TEST(Engine, OnlyACompletedRunCanBeResumed) {
  Chain c;
  bb::Engine engine(c.diagram, {0.1});
  EXPECT_THROW(engine.run_steps(1, nullptr, true), bb::ParameterError);  // none ran
  engine.run_steps(2);
  EXPECT_TRUE(engine.can_resume());
}

TEST(Engine, FeedthroughInputsSeeThisStepsOutputs) {
  Chain c;
  bb::Engine engine(c.diagram, {0.1});
  engine.run_steps(3);
  // mid's output at step k is 10k + src(k) = 20k; sink sees it in the same step.
  for (const auto& call : c.journal) {
    if (call.block == "sink" && call.callback == "outputs") {
      EXPECT_DOUBLE_EQ(call.input, 20.0 * static_cast<double>(call.step));
    }
  }
}

TEST(Engine, MultiRateHitsAndZeroOrderHold) {
  Spec slow{true, true, bb::SampleTime::discrete(0.3, 0.1)};
  Chain c({}, slow);
  bb::Engine engine(c.diagram, {0.1});
  engine.log_output(*c.mid, "y");
  engine.run_steps(8);
  EXPECT_EQ(callbacks_of(c.journal, "mid"),
            (std::vector<std::string>{"initialize@0", "outputs@1", "update@1", "outputs@4", "update@4",
                                      "outputs@7", "last_step@7", "terminate@7"}));
  // mid.y = 10k + src(k) = 20k at hits 1, 4, 7; held between; 0 before the first hit.
  EXPECT_EQ(engine.log().column("mid.y"), (std::vector<double>{0, 20, 20, 20, 80, 80, 80, 140}));
  // The fast sink sees the held value at every step.
  std::vector<double> sink_inputs;
  for (const auto& call : c.journal) {
    if (call.block == "sink" && call.callback == "outputs") sink_inputs.push_back(call.input);
  }
  EXPECT_EQ(sink_inputs, (std::vector<double>{0, 20, 20, 20, 80, 80, 80, 140}));
}

TEST(Engine, DurationIncludesBothEnds) {
  Chain c;
  bb::Engine engine(c.diagram, {1e-3});
  engine.log_output(*c.src, "y");
  const bb::RunResult r = engine.run(0.01);
  EXPECT_EQ(r.steps, 11);
  EXPECT_EQ(engine.log().rows(), 11u);
  EXPECT_DOUBLE_EQ(engine.log().time().back(), 0.01);
}

TEST(Engine, DurationsBeyondTwoToThe53StepsAreRefusedNotOverflowed) {
  Chain c;
  bb::Engine engine(c.diagram, {1e-3});
  EXPECT_EQ(engine.steps_for(9.0e12), 9000000000000001);
  // 1e16 s at 1 ms is 1e19 steps: past int64, it used to come back negative.
  for (double duration : {1e16, 9.3e15, 1e300}) {
    try {
      const std::int64_t steps = engine.steps_for(duration);
      ADD_FAILURE() << duration << " s gave " << steps << " steps";
    } catch (const bb::ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find("at most 2**53 steps"), std::string::npos) << e.what();
    }
  }
}

TEST(Engine, StopConditionEndsAfterTheStepAndTerminates) {
  Journal j;
  bb::Diagram d;
  auto& a = d.emplace<RecordingBlock>("a", j, Spec{false});
  auto& stopper = d.emplace<Stopper>(4);
  bb::Engine engine(d, {0.1});
  engine.log_output(stopper, "y");
  const bb::RunResult r = engine.run_steps(100);
  EXPECT_EQ(r.kind, bb::StopKind::StopRequested);
  EXPECT_EQ(r.steps, 5);
  EXPECT_EQ(r.block, "stopper");
  EXPECT_EQ(r.reason, "enough at step 4");
  EXPECT_EQ(engine.log().rows(), 5u);
  (void)a;
  const auto calls = callbacks_of(j, "a");
  EXPECT_EQ(calls.back(), "terminate@4");
  EXPECT_EQ(std::count(calls.begin(), calls.end(), "terminate@4"), 1);
}

TEST(Engine, ThrowingOutputsTerminatesEveryInitializedBlockAndKeepsTheLog) {
  Spec bad{true, true, {}, "outputs", 3};
  Chain c({}, bad);
  bb::Engine engine(c.diagram, {0.5});
  engine.log_output(*c.src, "y");
  try {
    engine.run_steps(10);
    FAIL() << "expected BlockError";
  } catch (const bb::BlockError& e) {
    EXPECT_EQ(e.block(), "mid");
    EXPECT_EQ(e.callback(), "outputs");
    EXPECT_DOUBLE_EQ(e.time(), 1.5);
    EXPECT_NE(std::string(e.what()).find("block 'mid' failed in outputs at t = 1.5 s"), std::string::npos)
        << e.what();
    // The original exception is nested, type intact.
    try {
      std::rethrow_if_nested(e);
      FAIL() << "nothing nested";
    } catch (const std::runtime_error& inner) {
      EXPECT_STREQ(inner.what(), "planted failure in outputs");
    }
  }
  EXPECT_EQ(engine.last_result().kind, bb::StopKind::Error);
  EXPECT_EQ(engine.log().rows(), 3u);  // steps 0..2 completed
  for (const char* b : {"src", "mid", "sink"}) {
    const auto calls = callbacks_of(c.journal, b);
    EXPECT_EQ(std::count_if(calls.begin(), calls.end(), [](const std::string& s) { return s.rfind("terminate", 0) == 0; }), 1)
        << b;
  }
  // Reverse of initialize order (sink, mid, src).
  std::vector<std::string> terms;
  for (const auto& call : c.journal) {
    if (call.callback == "terminate") terms.push_back(call.block);
  }
  EXPECT_EQ(terms, (std::vector<std::string>{"src", "mid", "sink"}));
}

TEST(Engine, ThrowingInitializeTerminatesOnlyTheBlocksInitializedBefore) {
  Spec bad{true, true, {}, "initialize", 0};
  Chain c({}, bad);  // initialize order: sink, mid (throws), src
  bb::Engine engine(c.diagram, {0.1});
  EXPECT_THROW(engine.run_steps(5), bb::BlockError);
  EXPECT_EQ(callbacks_of(c.journal, "sink"), (std::vector<std::string>{"initialize@0", "terminate@0"}));
  EXPECT_EQ(callbacks_of(c.journal, "mid"), (std::vector<std::string>{"initialize@0"}));
  EXPECT_TRUE(callbacks_of(c.journal, "src").empty());
}

TEST(Engine, ThrowingUpdateIsReportedAsUpdate) {
  Spec bad{true, true, {}, "update", 2};
  Chain c(bad);
  bb::Engine engine(c.diagram, {0.1});
  try {
    engine.run_steps(10);
    FAIL();
  } catch (const bb::BlockError& e) {
    EXPECT_EQ(e.block(), "sink");
    EXPECT_EQ(e.callback(), "update");
  }
}

TEST(Engine, InterruptFlagInterruptsAndTerminates) {
  Chain c;
  bb::Engine engine(c.diagram, {0.1});
  bb::InterruptFlag cancel;
  cancel.raise();
  const bb::RunResult r = engine.run_steps(100, &cancel);
  EXPECT_EQ(r.kind, bb::StopKind::Interrupted);
  EXPECT_EQ(r.steps, 1);
  EXPECT_EQ(callbacks_of(c.journal, "src").back(), "terminate@0");
}

TEST(Engine, ProcessInterruptEndsTheRunAfterTheStepItWasRaisedIn) {
  bb::Diagram d;
  auto& b = d.emplace<Interrupter>(4, Interrupter::How::Request);
  bb::Engine engine(d, {0.1});
  engine.log_output(b, "y");
  bb::clear_interrupt();
  const bb::RunResult r = engine.run_steps(100);
  bb::clear_interrupt();
  EXPECT_EQ(r.kind, bb::StopKind::Interrupted);
  EXPECT_EQ(r.steps, 5);
  EXPECT_EQ(engine.log().rows(), 5u);
  EXPECT_TRUE(b.terminated);
}

TEST(Engine, RunInterruptedFromABlockIsAnInterruptNotAnError) {
  bb::Diagram d;
  auto& b = d.emplace<Interrupter>(3, Interrupter::How::Throw);
  bb::Engine engine(d, {0.1});
  engine.log_output(b, "y");
  bb::RunResult r;
  EXPECT_NO_THROW(r = engine.run_steps(100));
  EXPECT_EQ(r.kind, bb::StopKind::Interrupted);
  EXPECT_EQ(r.steps, 3);  // step 3 never completed
  EXPECT_EQ(engine.log().rows(), 3u);
  EXPECT_TRUE(b.terminated);
}

TEST(Engine, RunTwiceGivesTheSameLog) {
  Chain c;
  bb::Engine engine(c.diagram, {0.1});
  engine.log_output(*c.sink, "y");
  engine.run_steps(20);
  const std::vector<double> first = engine.log().data();
  engine.run_steps(20);
  EXPECT_EQ(engine.log().data(), first);
}

TEST(Engine, LogInputFollowsTheConnectedOutput) {
  Chain c;
  bb::Engine engine(c.diagram, {0.1});
  engine.log_input(*c.sink, "u", "sink_in");
  engine.log_output(*c.mid, "y");
  engine.run_steps(4);
  EXPECT_EQ(engine.log().column("sink_in"), engine.log().column("mid.y"));
}

TEST(Engine, RejectsUnconnectedInputsAndBadStep) {
  Journal j;
  bb::Diagram d;
  d.emplace<RecordingBlock>("floating", j, Spec{});
  EXPECT_THROW(bb::Engine(d, {0.1}), bb::DiagramError);
  bb::Diagram empty;
  EXPECT_THROW(bb::Engine(empty, {0.0}), bb::ParameterError);
}

#if defined(__SSE__)
#include <xmmintrin.h>
TEST(Engine, FlushesSubnormalsOnlyDuringTheRun) {
  Chain c;
  bb::Engine engine(c.diagram, {0.1});
  const unsigned before = _mm_getcsr();
  engine.run_steps(3);
  EXPECT_EQ(_mm_getcsr(), before);
  // A block sees flush-to-zero inside the run.
  class Probe : public bb::Block {
   public:
    Probe() : bb::Block("probe") { declare_output("y", 1); }
    void outputs(bb::Context&, const bb::Inputs&, const bb::Outputs& y) override {
      volatile double tiny = 1e-300;
      y[0][0] = tiny * 1e-20;  // subnormal unless flushed
    }
  };
  bb::Diagram d;
  auto& p = d.emplace<Probe>();
  bb::Engine e2(d, {0.1});
  e2.log_output(p, "y");
  e2.run_steps(1);
  EXPECT_EQ(e2.log().column("probe.y")[0], 0.0);
  bb::Engine e3(d, {0.1, /*flush_denormals=*/false});
  e3.log_output(p, "y");
  e3.run_steps(1);
  EXPECT_GT(e3.log().column("probe.y")[0], 0.0);
}
#endif

TEST(Engine, BufferOwnerKeepsViewsValidAfterTheEngineIsGone) {
  Chain c;
  std::shared_ptr<void> owner;
  const double* y = nullptr;
  {
    bb::Engine engine(c.diagram, {0.1});
    engine.run_steps(3);
    y = engine.output_value(*c.mid, "y").data();
    owner = engine.buffer_owner();
  }
  EXPECT_DOUBLE_EQ(*y, 40.0);  // mid.y at step 2; ASan checks the read
}
