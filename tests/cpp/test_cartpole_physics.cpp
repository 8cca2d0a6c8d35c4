// The ODE plant against the nonlinear equations integrated by RK4.
#include <gtest/gtest.h>

#include <cmath>

#include "bb/presets/cartpole/cartpole.hpp"
#include "reference_model.hpp"

namespace {
struct Comparison {
  double max_phi_error = 0.0;
  double max_x_error = 0.0;
};

// Free (uncontrolled) response over `duration`: ODE plant at base step dt
// with `substeps`, against RK4 at 1e-5 s, compared at every base step.
Comparison free_response(const bb::CartPoleParams& p, double phi0, double duration, double dt, int substeps) {
  bb::CartPoleOptions o;
  o.params = p;
  o.dt = dt;
  o.substeps = substeps;
  o.initial.phi = phi0;
  bb::CartPole plant(o);
  bbtest::State ref{0.0, 0.0, phi0, 0.0};
  const double h = 1e-5;
  const int ref_per_step = static_cast<int>(std::lround(dt / h));
  Comparison c;
  const int steps = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k < steps; ++k) {
    plant.step(0.0);
    for (int i = 0; i < ref_per_step; ++i) ref = bbtest::rk4_step(p, ref, 0.0, h);
    const bb::CartPoleState s = plant.state();
    c.max_phi_error = std::max(c.max_phi_error, std::fabs(s.phi - ref[2]));
    c.max_x_error = std::max(c.max_x_error, std::fabs(s.x - ref[0]));
  }
  return c;
}
}  // namespace

TEST(CartPolePhysics, FreeResponseMatchesTheEquationsOfMotionOverHalfASecond) {
  bb::CartPoleParams p;  // b = 0.1
  const Comparison c = free_response(p, 0.05, 0.5, 1e-3, 1);
  EXPECT_LT(c.max_phi_error, 2e-3);
  RecordProperty("max_phi_error", std::to_string(c.max_phi_error));
}

TEST(CartPolePhysics, WholeFallWithTenSubstepsIsWithin1e3) {
  bb::CartPoleParams p;
  const Comparison c = free_response(p, 0.05, 1.0, 1e-3, 10);
  EXPECT_LT(c.max_phi_error, 1e-3);
}

TEST(CartPolePhysics, ErrorShrinksAboutTenfoldPerTenfoldSmallerStep) {
  bb::CartPoleParams p;
  const double coarse = free_response(p, 0.05, 0.5, 1e-3, 1).max_phi_error;
  const double fine = free_response(p, 0.05, 0.5, 1e-3, 10).max_phi_error;
  const double finer = free_response(p, 0.05, 0.5, 1e-3, 100).max_phi_error;
  // First order: ratio ~10 each time (allow 6..14).
  EXPECT_GT(coarse / fine, 6.0) << coarse << " " << fine;
  EXPECT_LT(coarse / fine, 14.0) << coarse << " " << fine;
  EXPECT_GT(fine / finer, 6.0) << fine << " " << finer;
  EXPECT_LT(fine / finer, 14.0) << fine << " " << finer;
}

TEST(CartPolePhysics, PlantEnergyAgreesWithTheReferenceFormula) {
  bb::CartPoleOptions o;
  o.initial = {0.1, 0.4, 0.3, -1.2};
  bb::CartPole plant(o);
  const bbtest::State q{0.1, 0.4, 0.3, -1.2};
  EXPECT_NEAR(plant.energy(), bbtest::energy(o.params, q), 1e-12);
}

// Frictionless and uncontrolled, over 10 s: ODE's first-order step lets the
// energy drift; the bound is 2% of the swing's energy scale (2 m g l) at
// 1 ms, and the drift shrinks with the step.
TEST(CartPolePhysics, FrictionlessEnergyDriftIsBoundedAndShrinksWithTheStep) {
  auto drift = [](int substeps) {
    bb::CartPoleOptions o;
    o.params.b = 0.0;
    o.initial.phi = 0.05;
    o.substeps = substeps;
    bb::CartPole plant(o);
    const double e0 = plant.energy();
    double worst = 0.0;
    for (int k = 0; k < 10000; ++k) {
      plant.step(0.0);
      worst = std::max(worst, std::fabs(plant.energy() - e0));
    }
    return worst;
  };
  const bb::CartPoleParams p;
  const double scale = 2.0 * p.m * p.g * p.l;  // 1.176 J
  const double at_1ms = drift(1);
  const double at_100us = drift(10);
  EXPECT_LT(at_1ms / scale, 0.02) << at_1ms;
  EXPECT_LT(at_100us, at_1ms / 5.0) << at_100us << " vs " << at_1ms;
  RecordProperty("energy_drift_1ms_J", std::to_string(at_1ms));
  RecordProperty("energy_drift_100us_J", std::to_string(at_100us));
}
