// The model plants and the discrete state-space block.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "bb/block_api/engine.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/blocks/sources.hpp"
#include "bb/blocks/state_space.hpp"
#include "bb/presets/cartpole/cartpole.hpp"
#include "bb/presets/cartpole/cartpole_models.hpp"
#include "reference_model.hpp"

TEST(StateSpaceBlock, FirstOrderStepResponseIsExact) {
  // Discretized 2/(s+2) at 10 ms: a = exp(-0.02), b = 1 - a.
  const double a = std::exp(-0.02);
  bb::blocks::StateSpaceOptions o{{{a}}, {{1.0 - a}}, {{1.0}}, {{0.0}}, {}, {"u"}, {"y"}, 0.0, {}};
  bb::Diagram d;
  auto& one = d.emplace<bb::blocks::Constant>(std::vector<double>{1.0}, "one");
  auto& ss = d.emplace<bb::blocks::StateSpace>(o);
  d.connect(one, "y", ss, "u");
  bb::Engine engine(d, {0.01});
  engine.log_output(ss, "y");
  engine.run(1.0);
  const auto y = engine.log().column("state_space.y");
  for (std::size_t k = 0; k < y.size(); ++k) {
    EXPECT_NEAR(y[k], 1.0 - std::exp(-0.02 * static_cast<double>(k)), 1e-12) << k;
  }
  EXPECT_FALSE(ss.input_ports()[0].direct_feedthrough);
}

TEST(StateSpaceBlock, AnOffsetIsAddedToEachUpdate) {
  // x[k+1] = 0.5 x + u + 1 from x0 = 2 with u = 0: the fixed point x = 2 holds
  bb::blocks::StateSpaceOptions o{{{0.5}}, {{1.0}}, {{1.0}}, {{0.0}}, {2.0}, {"u"}, {"y"}, 0.0, {1.0}};
  bb::Diagram d;
  auto& zero = d.emplace<bb::blocks::Constant>(std::vector<double>{0.0}, "zero");
  auto& ss = d.emplace<bb::blocks::StateSpace>(o);
  d.connect(zero, "y", ss, "u");
  bb::Engine engine(d, {0.01});
  engine.log_output(ss, "y");
  engine.run_steps(5);
  EXPECT_EQ(engine.log().column("state_space.y"), (std::vector<double>(5, 2.0)));
  o.offset = {1.0, 2.0};
  try {
    bb::blocks::StateSpace bad(o);
    FAIL();
  } catch (const bb::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'offset'"), std::string::npos) << e.what();
  }
}

TEST(StateSpaceBlock, ShapesAreCheckedByName) {
  bb::blocks::StateSpaceOptions o{{{1.0}}, {{1.0, 2.0}}, {{1.0}}, {{0.0}}, {}, {"u"}, {"y"}, 0.0, {}};
  try {
    bb::blocks::StateSpace bad(o);
    FAIL();
  } catch (const bb::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'B': row 0 has 2 columns, expected 1"), std::string::npos) << e.what();
  }
}

TEST(NonlinearModel, MatchesTheIndependentRk4Reference) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.3;
  o.substeps = 10;
  bb::Diagram d;
  auto& plant = d.emplace<bb::CartPoleNonlinearModel>(o);
  auto& push = d.emplace<bb::blocks::Constant>(std::vector<double>{0.5}, "push");
  d.connect(push, "y", plant, "force");
  bb::Engine engine(d);
  engine.log_output(plant, "phi");
  engine.run(1.0);
  const auto phi = engine.log().column("nonlinear_model.phi");
  bbtest::State ref{0.0, 0.0, 0.3, 0.0};
  double worst = 0.0;
  for (std::size_t k = 0; k + 1 < phi.size(); ++k) {
    worst = std::max(worst, std::fabs(phi[k] - ref[2]));
    for (int i = 0; i < 100; ++i) ref = bbtest::rk4_step(o.params, ref, 0.5, 1e-5);
  }
  EXPECT_LT(worst, 1e-9);
}

namespace {
// phi over `seconds` of an open-loop run of `plant` (no actuator force).
std::vector<double> open_loop_phi(std::unique_ptr<bb::CartPolePlant> owned, double seconds) {
  bb::Diagram d;
  bb::CartPolePlant& plant = *owned;
  d.add(std::move(owned));
  auto& zero = d.emplace<bb::blocks::Constant>(std::vector<double>{0.0}, "zero");
  d.connect(zero, "y", plant, "force");
  bb::Engine engine(d);
  engine.log_output(plant, "phi", "phi");
  engine.run(seconds);
  return engine.log().column("phi");
}
}  // namespace

// Loads at points of the pole other than the tip, and not along x: the
// nonlinear model's generalized forces against ODE's rigid bodies.
TEST(NonlinearModel, LoadsAnywhereOnThePoleMatchTheOdePlant) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.1;
  o.phi_limit = 10.0;
  o.substeps = 20;
  bb::Disturbance mid = bb::tip_force(0.05, 0.5, 0.3);
  mid.at = "pole";
  mid.offset = {0.0, 0.0, o.params.l};  // at the centre of mass
  bb::Disturbance down = bb::tip_force(0.1, 2.0, 0.2);
  down.direction = {0.0, 0.0, -1.0};  // pressing the tip down along -z
  o.disturbances = {mid, down};
  const auto ode = open_loop_phi(std::make_unique<bb::CartPole>(o), 0.5);
  const auto model = open_loop_phi(std::make_unique<bb::CartPoleNonlinearModel>(o), 0.5);
  o.disturbances.clear();
  const auto free = open_loop_phi(std::make_unique<bb::CartPoleNonlinearModel>(o), 0.5);
  ASSERT_EQ(ode.size(), model.size());
  double worst = 0.0, effect = 0.0;
  for (std::size_t k = 0; k < ode.size(); ++k) {
    worst = std::max(worst, std::fabs(ode[k] - model[k]));
    effect = std::max(effect, std::fabs(model[k] - free[k]));
  }
  EXPECT_LT(worst, 2e-4) << "effect of the loads " << effect;
  EXPECT_GT(effect, 100 * worst);
}

TEST(LinearModel, TakesLoadsOnlyOnTheCartAndAtTheTip) {
  bb::CartPoleOptions o;
  o.disturbances = {bb::cart_force(0.0, 1.0), bb::tip_impulse(0.5, 0.1)};
  EXPECT_NO_THROW(bb::CartPoleLinearModel({}, {}, o));
  bb::Disturbance mid = bb::tip_force(0.0, 1.0);
  mid.at = "pole";
  mid.offset = {0.0, 0.0, 0.3};
  o.disturbances.push_back(mid);
  try {
    bb::CartPoleLinearModel plant({}, {}, o);
    ADD_FAILURE() << "a load at the pole's middle was taken";
  } catch (const bb::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'disturbances[2].at': 'pole' with offset (0, 0, 0.3) m "
                                         "is not a place the linear model takes"),
              std::string::npos)
        << e.what();
  }
}
