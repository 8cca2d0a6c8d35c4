// Bad parameters and bad inputs: clear errors, no crash.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include <ode/ode.h>
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include "bb/block_api/block_error.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/block_api/non_finite_signal_error.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/ode_runtime/physics_engine_error.hpp"
#include "bb/presets/cartpole/cartpole.hpp"

namespace {
void expect_parameter_error(const std::function<void(bb::CartPoleOptions&)>& spoil, const std::string& name) {
  bb::CartPoleOptions o;
  spoil(o);
  try {
    bb::CartPole plant(o);
    ADD_FAILURE() << "expected ParameterError for " << name;
  } catch (const bb::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'" + name), std::string::npos) << e.what();
  }
}

// Output "y": 1 N until step `bad_at`, then `bad`.
class BadForce : public bb::Block {
 public:
  BadForce(std::int64_t bad_at, double bad) : bb::Block("controller"), bad_at_(bad_at), bad_(bad) {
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
}  // namespace

TEST(CartPoleParams, InvalidValuesNameTheParameter) {
  expect_parameter_error([](auto& o) { o.params.M = 0.0; }, "M");
  expect_parameter_error([](auto& o) { o.params.M = -1.0; }, "M");
  expect_parameter_error([](auto& o) { o.params.m = 0.0; }, "m");
  expect_parameter_error([](auto& o) { o.params.I = -0.1; }, "I");
  expect_parameter_error([](auto& o) { o.params.l = 0.0; }, "l");
  expect_parameter_error([](auto& o) { o.params.b = NAN; }, "b");
  expect_parameter_error([](auto& o) { o.params.g = std::numeric_limits<double>::infinity(); }, "g");
  expect_parameter_error([](auto& o) { o.dt = 0.0; }, "dt");
  expect_parameter_error([](auto& o) { o.dt = -1e-3; }, "dt");
  expect_parameter_error([](auto& o) { o.substeps = 0; }, "substeps");
  expect_parameter_error([](auto& o) { o.force_limit = 0.0; }, "force_limit");
  expect_parameter_error([](auto& o) { o.initial.phi = NAN; }, "initial.phi");
  expect_parameter_error([](auto& o) { o.sensors[2].noise_std = -1.0; }, "sensors.phi.noise_std");
  expect_parameter_error([](auto& o) { o.disturbances.push_back(bb::tip_impulse(-1.0, 1.0)); },
                         "disturbances[0].time");
}

// Values that used to reach ODE and abort the process (SIGABRT in
// dxNormalize4) or overflow the physics: each is rejected, named.
TEST(CartPoleParams, AbsurdValuesAreRejectedBeforeTheyReachOde) {
  expect_parameter_error([](auto& o) { o.params.M = 1e308; }, "M");
  expect_parameter_error([](auto& o) { o.params.m = 1e-300; }, "m");
  expect_parameter_error([](auto& o) { o.params.l = 1e200; }, "l");
  expect_parameter_error([](auto& o) { o.params.I = 1e300; }, "I");
  expect_parameter_error([](auto& o) { o.params.b = 1e300; }, "b");
  expect_parameter_error([](auto& o) { o.params.g = 1e300; }, "g");
  expect_parameter_error([](auto& o) { o.dt = 1e300; }, "dt");
  expect_parameter_error([](auto& o) { o.initial.x_dot = 1e300; }, "initial.x_dot");
  expect_parameter_error([](auto& o) { o.divergence_bound = 1e300; }, "divergence_bound");
  // An impulse acts as value / dt for one step: 1e300 N s would be 1e303 N.
  expect_parameter_error([](auto& o) { o.disturbances.push_back(bb::tip_impulse(1.0, 1e300)); },
                         "disturbances[0].value");
  expect_parameter_error(
      [](auto& o) { o.disturbances.push_back(bb::cart_force(1.0, -1e300, 1.0)); },
      "disturbances[0].value");
}

TEST(CartPoleParams, TheLargestImpulseAndForceAreAccepted) {
  bb::CartPoleOptions o;
  o.disturbances.push_back(bb::tip_impulse(1.0, o.max_force() * o.dt));
  o.disturbances.push_back(bb::cart_force(1.0, -o.max_force(), 1.0));
  EXPECT_NO_THROW(bb::CartPole plant(o));
}

// Every corner of the parameter ranges (each at its bound, the others at
// their defaults, and the two mass-ratio extremes), pushed hard at the tip
// and at the cart: the physics stays finite and ODE raises nothing.
TEST(CartPoleParams, EveryCornerOfTheRangesRuns) {
  std::vector<std::function<void(bb::CartPoleOptions&)>> corners = {
      [](auto& o) { o.params.M = 1e-6; },  [](auto& o) { o.params.M = 1e6; },
      [](auto& o) { o.params.m = 1e-6; },  [](auto& o) { o.params.m = 1e6; },
      [](auto& o) { o.params.l = 1e-4; },  [](auto& o) { o.params.l = 1e3; },
      [](auto& o) { o.params.I = 0.0; },   [](auto& o) { o.params.I = 1e6; },
      [](auto& o) { o.params.b = 1e6; },   [](auto& o) { o.params.g = 1e3; },
      [](auto& o) { o.dt = 1e-7; },        [](auto& o) { o.dt = 1.0; },
      [](auto& o) { o.params.M = 1e-6, o.params.m = 1e6, o.params.I = 0.0, o.params.l = 1e-4; },
      [](auto& o) { o.params.M = 1e6, o.params.m = 1e-6, o.params.I = 0.0, o.params.l = 1e3; },
  };
  for (std::size_t i = 0; i < corners.size(); ++i) {
    for (double impulse_share : {1e-6, 1.0}) {  // a small push and the largest accepted
      bb::CartPoleOptions o;
      o.initial.phi = 0.1;
      o.phi_limit = std::numeric_limits<double>::infinity();
      corners[i](o);
      const double most = o.max_force() * o.dt * impulse_share;
      o.disturbances = {bb::tip_impulse(2 * o.dt, most), bb::cart_impulse(5 * o.dt, -most)};
      bb::Diagram d;
      auto& plant = d.emplace<bb::CartPole>(o);
      auto& ctrl = d.emplace<BadForce>(0, 0.0);
      d.connect(ctrl, "force", plant, "force");
      bb::Engine engine(d, bb::EngineOptions{o.dt});
      bb::RunResult r;
      ASSERT_NO_THROW(r = engine.run_steps(200)) << "corner " << i << " share " << impulse_share;
      EXPECT_TRUE(r.kind == bb::StopKind::Completed || r.reason.rfind("diverged: ", 0) == 0)
          << "corner " << i << ": " << r.reason;
      const bb::CartPoleState s = plant.state();
      for (double v : {s.x, s.x_dot, s.phi, s.phi_dot}) EXPECT_TRUE(std::isfinite(v)) << "corner " << i;
    }
  }
}

TEST(CartPoleState, SetStateRejectsWhatOdeCannotTake) {
  bb::CartPole plant;
  for (double bad : {std::nan(""), 1e300, -std::numeric_limits<double>::infinity()}) {
    try {
      plant.set_state({0.0, 0.0, bad, 0.0});
      ADD_FAILURE() << "expected ParameterError for phi = " << bad;
    } catch (const bb::ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find("'state.phi'"), std::string::npos) << e.what();
    }
  }
  plant.set_state({0.0, 0.0, 0.2, 0.0});
  EXPECT_DOUBLE_EQ(plant.state().phi, 0.2);
}

// ODE's debug handler used to be its default, which prints "ODE INTERNAL
// ERROR" and aborts the process. Now it throws; the process carries on.
TEST(OdeRuntime, AnInternalErrorIsAnExceptionNotAnAbort) {
  bb::CartPole plant;  // installs blockbridge's ODE handlers
  dWorldID world = dWorldCreate();
  dBodyID body = dBodyCreate(world);
  const dQuaternion zero = {0.0, 0.0, 0.0, 0.0};  // cannot be normalized
  try {
    dBodySetQuaternion(body, zero);
    ADD_FAILURE() << "ODE accepted a zero quaternion";
  } catch (const bb::PhysicsEngineError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("ODE internal error ", 0), 0u) << e.what();
  }
  dWorldDestroy(world);
  // The plant's own world is untouched and still steps.
  plant.set_state({0.0, 0.0, 0.1, 0.0});
  plant.step(0.0);
  EXPECT_TRUE(std::isfinite(plant.state().phi));
}

namespace {
// Reaches past the plant's checks to its physics step, as nothing else can.
class UncheckedCartPole : public bb::CartPole {
 public:
  // One plant step with `cart` N on the cart and `tip` N along +x at the tip.
  void advance_raw(double cart, double tip) {
    const bb::Load at_tip{bb::kPoleLink, {0.0, 0.0, 2.0 * options().params.l}, {tip, 0.0, 0.0}};
    bb::CartPole::advance(&cart, &at_tip, 1);
  }
};

// An exception out of ODE's step unwinds past the frames that own ODE's job
// records (2 x 80 bytes per failure): the one known leak of a failed step.
// The leak checker is told so for the steps these tests make fail.
#if defined(__SANITIZE_ADDRESS__)
using ExpectedOdeLeak = __lsan::ScopedDisabler;
#else
struct ExpectedOdeLeak {
  ExpectedOdeLeak() {}  // user-provided, as the sanitizer's: a scope guard, not an unused variable
};
#endif
}  // namespace

TEST(OdeRuntime, AWorldThatFailedIsNeverSteppedAgainAndIsRebuilt) {
  UncheckedCartPole plant;
  try {
    const ExpectedOdeLeak leak;
    plant.advance_raw(1e300, 1e300);  // overflows inside ODE's step
    FAIL() << "ODE took a 1e300 N force";
  } catch (const bb::PhysicsEngineError& e) {
    EXPECT_NE(std::string(e.what()).find("plant 'plant': ODE internal error"), std::string::npos) << e.what();
  }
  try {
    plant.advance_raw(0.0, 0.0);
    FAIL() << "a failed world stepped again";
  } catch (const bb::PhysicsEngineError& e) {
    EXPECT_NE(std::string(e.what()).find("failed in an earlier step"), std::string::npos) << e.what();
  }
  // set_state (as every run's initialize) rebuilds it: it steps like a new plant.
  bb::CartPole fresh;
  for (bb::CartPole* p : {static_cast<bb::CartPole*>(&plant), &fresh}) {
    p->set_state({0.0, 0.0, 0.1, 0.0});
    for (int k = 0; k < 100; ++k) p->step(1.0);
  }
  EXPECT_EQ(plant.state().phi, fresh.state().phi);
  EXPECT_EQ(plant.state().x_dot, fresh.state().x_dot);
}

TEST(OdeRuntime, APlantDestroyedAfterAFailureDoesNotCrash) {
  auto plant = std::make_unique<UncheckedCartPole>();
  {
    const ExpectedOdeLeak leak;
    EXPECT_THROW(plant->advance_raw(1e300, 1e300), bb::PhysicsEngineError);
  }
  plant.reset();  // destroying a failed world would trip ODE again: it is kept
  bb::CartPole next;
  next.step(1.0);
  EXPECT_TRUE(std::isfinite(next.state().x_dot));
}

TEST(CartPoleInputs, StepOutsideADiagramRejectsAnAbsurdForce) {
  bb::CartPole plant;
  for (double bad : {std::nan(""), 1e300, -2.0 * plant.max_force()}) {
    try {
      plant.step(bad);
      ADD_FAILURE() << "step took " << bad;
    } catch (const bb::ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find("'force'"), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(std::isfinite(plant.state().x_dot));
}

TEST(CartPoleParams, MessageSaysValueAndExpectation) {
  bb::CartPoleOptions o;
  o.params.M = -2.5;
  try {
    bb::CartPole plant(o);
    FAIL();
  } catch (const bb::ParameterError& e) {
    EXPECT_STREQ(e.what(),
                 "CartPole: parameter 'M (cart mass, kg)' = -2.5 is invalid: expected a value in [1e-06, 1e+06] kg");
  }
}

TEST(CartPoleInputs, NonFiniteForceStopsTheRunAndIsNeverApplied) {
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}) {
    bb::Diagram d;
    auto& plant = d.emplace<bb::CartPole>();
    auto& ctrl = d.emplace<BadForce>(3, bad);
    d.connect(ctrl, "force", plant, "force");
    bb::Engine engine(d);
    engine.log_output(plant, "x_dot");
    engine.log_probe(plant, "force_applied");
    try {
      engine.run(1.0);
      FAIL() << "expected BlockError for force " << bad;
    } catch (const bb::BlockError& e) {
      EXPECT_EQ(e.block(), "plant");
      EXPECT_EQ(e.callback(), "update");
      EXPECT_NE(std::string(e.what()).find("input 'force' is"), std::string::npos) << e.what();
      EXPECT_THROW(std::rethrow_if_nested(e), bb::NonFiniteSignalError);
    }
    EXPECT_EQ(engine.log().rows(), 3u);
    EXPECT_EQ(ctrl.terminated, 1);
    for (double f : engine.log().column("plant.force_applied")) EXPECT_EQ(f, 1.0);
    EXPECT_TRUE(std::isfinite(plant.state().x_dot));
  }
}

TEST(CartPoleInputs, ForceIsClampedToTheLimit) {
  bb::Diagram d;
  bb::CartPoleOptions o;
  o.force_limit = 0.5;
  auto& plant = d.emplace<bb::CartPole>(o);
  auto& ctrl = d.emplace<BadForce>(2, -7.0);
  d.connect(ctrl, "force", plant, "force");
  bb::Engine engine(d);
  engine.log_probe(plant, "force_applied");
  engine.run_steps(4);
  EXPECT_EQ(engine.log().column("plant.force_applied"), (std::vector<double>{0.5, 0.5, -0.5, -0.5}));
}
