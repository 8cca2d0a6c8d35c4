// What no plant (ODE, nonlinear model, linear model) lets through to its
// physics: a diverged state stops the run whatever the limits, an absurd
// force is an error and never applied, absurd parameters are rejected.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "bb/block_api/engine.hpp"
#include "bb/blocks/sources.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/ode_runtime/physics_engine_error.hpp"
#include "bb/presets/cartpole/cartpole.hpp"
#include "bb/presets/cartpole/cartpole_models.hpp"

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// No limits at all: only the divergence bound can stop these runs.
bb::CartPoleOptions unlimited() {
  bb::CartPoleOptions o;
  o.phi_limit = kInf;
  o.track_limit = kInf;
  return o;
}

// Each plant kind behind the shared shell, by name.
std::unique_ptr<bb::CartPolePlant> make_plant(const std::string& kind, const bb::CartPoleOptions& o) {
  if (kind == "ode") return std::make_unique<bb::CartPole>(o, "plant");
  if (kind == "nonlinear") return std::make_unique<bb::CartPoleNonlinearModel>(o, "plant");
  // Linear: every state grows by 2 % a step, and the force does nothing.
  bb::CartPoleLinearModel::Matrix4 ad{};
  for (std::size_t i = 0; i < 4; ++i) ad[i][i] = 1.02;
  return std::make_unique<bb::CartPoleLinearModel>(ad, bb::CartPoleLinearModel::Input4x2{}, o, "plant");
}

// Output "force": `good` N until step `bad_at`, then `bad`.
class ForceAt : public bb::Block {
 public:
  ForceAt(std::int64_t bad_at, double bad) : bb::Block("controller"), bad_at_(bad_at), bad_(bad) {
    declare_output("force", 1);
  }
  void outputs(bb::Context& ctx, const bb::Inputs&, const bb::Outputs& y) override {
    y[0][0] = ctx.step() >= bad_at_ ? bad_ : 1.0;
  }
  void terminate(bb::Context&) override { ++terminated; }
  int terminated = 0;

 private:
  std::int64_t bad_at_;
  double bad_;
};

struct Loop {
  bb::Diagram d;
  bb::CartPolePlant* plant = nullptr;
  std::unique_ptr<bb::Engine> engine;
  // Negative damping, u = +gain x_dot (state feedback K = [0, -gain, 0, 0]):
  // the cart's speed grows exponentially from x_dot0 = 1 m/s.
  Loop(const std::string& kind, const bb::CartPoleOptions& o, double gain) {
    auto owned = make_plant(kind, o);
    plant = owned.get();
    d.add(std::move(owned));
    bb::blocks::StateFeedbackOptions f;
    f.k = {0.0, -gain, 0.0, 0.0};
    f.output_port = "force";
    auto& ctrl = d.emplace<bb::blocks::StateFeedback>(f, "controller");
    for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) d.connect(*plant, s, ctrl, s);
    d.connect(ctrl, "force", *plant, "force");
    engine = std::make_unique<bb::Engine>(d, bb::EngineOptions{o.dt});
    for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) engine->log_output(*plant, s, s);
  }
};

}  // namespace

class EveryPlant : public ::testing::TestWithParam<std::string> {};

INSTANTIATE_TEST_SUITE_P(Divergence, EveryPlant, ::testing::Values("ode", "nonlinear", "linear"));

TEST_P(EveryPlant, ADivergedStateStopsTheRunWhateverTheLimits) {
  bb::CartPoleOptions o = unlimited();
  o.initial.x_dot = 1.0;
  o.params.g = 0.0;  // the pendulum stays put; only the cart runs away
  Loop loop(GetParam(), o, 10.0);  // its force at the bound, 1e7 N, is within max_force()
  const bb::RunResult r = loop.engine->run(60.0);
  ASSERT_EQ(r.kind, bb::StopKind::StopRequested) << bb::to_string(r.kind);
  EXPECT_EQ(r.block, "plant");
  EXPECT_EQ(r.reason.rfind("diverged: |x_dot| = ", 0), 0u) << r.reason;
  EXPECT_NE(r.reason.find(" m/s exceeds 1e+06 at t = "), std::string::npos) << r.reason;
  // It stops at the first step whose state is past the bound.
  const auto x_dot = loop.engine->log().column("x_dot");
  ASSERT_GE(x_dot.size(), 2u);
  EXPECT_GT(std::fabs(x_dot.back()), 1e6);
  EXPECT_LE(std::fabs(x_dot[x_dot.size() - 2]), 1e6);
  // ... and that state is never integrated further.
  EXPECT_EQ(loop.plant->state().x_dot, x_dot.back());
  if (GetParam() == "linear") {
    // x_dot[k] = 1.02^k exactly: first past 1e6 at k = ceil(ln 1e6 / ln 1.02) = 698.
    EXPECT_EQ(r.steps, 699);
  }
}

TEST(CartPoleShellStops, DivergenceIsReportedBeforeTheLimits) {
  // The linear plant's x = x_dot = 1.02^k: past 1e6 at step 698, where the
  // track limit (also 1e6) and the divergence bound are crossed together.
  bb::CartPoleOptions o;
  o.initial.x = 1.0;
  o.initial.x_dot = 1.0;
  o.track_limit = 1e6;
  Loop loop("linear", o, 0.0);
  const bb::RunResult r = loop.engine->run(60.0);
  ASSERT_EQ(r.kind, bb::StopKind::StopRequested);
  EXPECT_EQ(r.steps, 699);
  EXPECT_EQ(r.reason.rfind("diverged: |x| = ", 0), 0u) << r.reason;
}

namespace {
// plant <- ForceAt(bad_at, bad), logging the applied-force probe as "force".
struct ForcedLoop {
  bb::Diagram d;
  bb::CartPolePlant* plant = nullptr;
  ForceAt* ctrl = nullptr;
  std::unique_ptr<bb::Engine> engine;
  ForcedLoop(const std::string& kind, const bb::CartPoleOptions& o, std::int64_t bad_at, double bad) {
    auto owned = make_plant(kind, o);
    plant = owned.get();
    d.add(std::move(owned));
    ctrl = &d.emplace<ForceAt>(bad_at, bad);
    d.connect(*ctrl, "force", *plant, "force");
    engine = std::make_unique<bb::Engine>(d);
    engine->log_probe(*plant, "force_applied", "force");
  }
};
}  // namespace

TEST_P(EveryPlant, AnAbsurdForceStopsTheRunAndIsNeverApplied) {
  for (double bad : {1e200, -1e300, 1.7e7}) {  // max_force() is 1.6e7 N here
    ForcedLoop loop(GetParam(), unlimited(), 3, bad);
    const bb::RunResult r = loop.engine->run(1.0);
    ASSERT_EQ(r.kind, bb::StopKind::StopRequested) << bad;
    EXPECT_EQ(r.block, "plant");
    EXPECT_EQ(r.reason.rfind("diverged: |force| = ", 0), 0u) << r.reason;
    EXPECT_NE(r.reason.find(" N exceeds 1.60487e+07 N at t = 0.003 s"), std::string::npos) << r.reason;
    // The log up to the stop survives and shows what was asked for.
    EXPECT_EQ(loop.engine->log().column("force"), (std::vector<double>{1.0, 1.0, 1.0, bad}));
    EXPECT_EQ(loop.ctrl->terminated, 1);
    // Never applied: the state is that of exactly three steps of 1 N.
    ForcedLoop three(GetParam(), unlimited(), 1000, bad);
    three.engine->run_steps(4);  // rows 0..3: three advances
    EXPECT_EQ(loop.plant->state().x_dot, three.plant->state().x_dot);
    EXPECT_EQ(loop.plant->state().phi, three.plant->state().phi);
  }
}

TEST_P(EveryPlant, AForceLimitClampsAnAbsurdForceBeforeTheCheck) {
  bb::CartPoleOptions o = unlimited();
  o.force_limit = 40.0;
  bb::Diagram d;
  auto owned = make_plant(GetParam(), o);
  bb::CartPolePlant& plant = *owned;
  d.add(std::move(owned));
  auto& ctrl = d.emplace<ForceAt>(1, 1e300);
  d.connect(ctrl, "force", plant, "force");
  bb::Engine engine(d);
  engine.log_probe(plant, "force_applied");
  EXPECT_EQ(engine.run_steps(3).kind, bb::StopKind::Completed);
  EXPECT_EQ(engine.log().column("plant.force_applied"), (std::vector<double>{1.0, 40.0, 40.0}));
}

TEST(CartPoleBounds, MaxForceIsTheSmallestMassMatrixEigenvalueOverTheStep) {
  // Defaults: mass matrix [[0.7, -0.06], [-0.06, 0.024]] at phi = 0, whose
  // smallest eigenvalue is 0.0187157...; tip lever sqrt(1 + 4 l^2) = sqrt(1.36).
  const double a = 0.7, c = 0.024, b = 0.06;
  const double lambda_min = 0.5 * (a + c - std::sqrt((a - c) * (a - c) + 4 * b * b));
  bb::CartPoleOptions o;
  EXPECT_NEAR(o.max_force(), 1e6 * lambda_min / (1e-3 * std::sqrt(1.36)), 1e-6 * o.max_force());
  o.dt = 1e-2;
  o.divergence_bound = 10.0;
  EXPECT_NEAR(o.max_force(), 10.0 * lambda_min / (1e-2 * std::sqrt(1.36)), 1e-6 * o.max_force());
}
