// Sensors, disturbances, stop conditions and independence of plants.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "bb/block_api/engine.hpp"
#include "bb/blocks/sources.hpp"
#include "bb/presets/cartpole/cartpole.hpp"

namespace {
struct OpenLoop {
  bb::Diagram d;
  bb::CartPole* plant;
  std::unique_ptr<bb::Engine> engine;
  explicit OpenLoop(const bb::CartPoleOptions& o, double force = 0.0) {
    plant = &d.emplace<bb::CartPole>(o);
    auto& c = d.emplace<bb::blocks::Constant>(std::vector<double>{force}, "force");
    d.connect(c, "y", *plant, "force");
    engine = std::make_unique<bb::Engine>(d, bb::EngineOptions{o.dt});
    for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) engine->log_output(*plant, s, s);
  }
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}
}  // namespace

TEST(CartPoleSensors, NoiseIsSeededGaussianAndReproducible) {
  bb::CartPoleOptions o;
  o.params.g = 0.0;  // the true state stays at rest, so outputs are pure noise
  o.sensors[2].noise_std = 0.01;
  o.seed = 42;
  OpenLoop a(o), b(o);
  a.engine->run_steps(20000);
  b.engine->run_steps(20000);
  const auto phi = a.engine->log().column("phi");
  EXPECT_EQ(phi, b.engine->log().column("phi"));  // same seed, same bytes
  double var = 0;
  for (double v : phi) var += v * v;
  EXPECT_NEAR(std::sqrt(var / static_cast<double>(phi.size())), 0.01, 0.0005);
  EXPECT_NEAR(mean(phi), 0.0, 0.0005);
  for (double v : a.engine->log().column("x")) EXPECT_EQ(v, 0.0);  // other sensors untouched

  o.seed = 43;
  OpenLoop c(o);
  c.engine->run_steps(20000);
  EXPECT_NE(c.engine->log().column("phi"), phi);
  a.engine->run_steps(20000);  // a rerun restarts the noise sequence
  EXPECT_EQ(a.engine->log().column("phi"), phi);
}

TEST(CartPoleSensors, QuantizationRoundsToTheResolution) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.1234;
  o.sensors[2].quantum = 0.01;
  OpenLoop a(o);
  a.engine->run_steps(1);
  EXPECT_NEAR(a.engine->log().column("phi")[0], 0.12, 1e-15);
}

TEST(CartPoleDisturbances, CartImpulseGivesTheImpulseMomentumVelocities) {
  bb::CartPoleOptions o;
  o.disturbances.push_back(bb::cart_impulse(0.5, 0.2));
  OpenLoop a(o);
  a.engine->run_steps(502);
  const auto xd = a.engine->log().column("x_dot");
  const auto pd = a.engine->log().column("phi_dot");
  // The state at row 501 (after the impulse step). From the mass matrix at
  // phi = 0: dx_dot = J (I+ml^2)/p, dphi_dot = J m l / p (= J * B).
  EXPECT_NEAR(xd[500], 0.0, 1e-12);
  EXPECT_NEAR(xd[501], 0.2 * 1.8182, 0.01 * 0.2 * 1.8182);
  EXPECT_NEAR(pd[501], 0.2 * 4.5455, 0.01 * 0.2 * 4.5455);
}

TEST(CartPoleDisturbances, TipImpulseSpinsThePendulumTowardsIt) {
  bb::CartPoleOptions o;
  o.disturbances.push_back(bb::tip_impulse(0.0, 0.1));
  OpenLoop a(o);
  a.engine->run_steps(2);
  // Generalized impulses (J, -2 l J) on the mass matrix [[M+m, -ml], [-ml, I+ml^2]].
  const bb::CartPoleParams p;
  const double a11 = p.M + p.m, a12 = -p.m * p.l, a22 = p.I + p.m * p.l * p.l, det = a11 * a22 - a12 * a12;
  const double j1 = 0.1, j2 = -2.0 * p.l * 0.1;
  const double dxd = (a22 * j1 - a12 * j2) / det, dpd = (a11 * j2 - a12 * j1) / det;
  EXPECT_NEAR(a.engine->log().column("x_dot")[1], dxd, 0.01 * std::fabs(dxd));
  EXPECT_NEAR(a.engine->log().column("phi_dot")[1], dpd, 0.01 * std::fabs(dpd));
  EXPECT_LT(dpd, 0.0);  // pushed towards +x, it leans towards +x: phi < 0
}

TEST(CartPoleDisturbances, ForceStepsChangeMomentumByTheirImpulse) {
  for (auto make : {bb::cart_force, bb::tip_force}) {
    bb::CartPoleOptions o;
    o.params.b = 0.0;
    o.initial.phi = 0.02;
    o.disturbances.push_back(make(0.1, 0.3, 0.25));  // 0.3 N for 0.25 s
    OpenLoop a(o, 0.05);                               // plus a 0.05 N actuator force
    const double p0 = a.plant->momentum_x();
    a.engine->run(0.5);  // 500 plant steps: rows t = 0 .. 0.5, the plant ending at the last
    // Joint forces are internal and the slider pushes only across x, so
    // only the applied forces change the bodies' x momentum.
    const double impulse = 0.3 * 0.25 + 0.05 * 500 * 1e-3;
    EXPECT_NEAR(a.plant->momentum_x() - p0, impulse, 1e-9);
  }
}

TEST(CartPoleStops, PhiLimitSaysWhichAndWhen) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.1;
  o.phi_limit = 0.5;
  OpenLoop a(o);
  const bb::RunResult r = a.engine->run(5.0);
  EXPECT_EQ(r.kind, bb::StopKind::StopRequested);
  EXPECT_EQ(r.block, "plant");
  EXPECT_EQ(r.reason.rfind("phi limit: |phi| = ", 0), 0u) << r.reason;
  const double phi_last = a.engine->log().column("phi").back();
  const double phi_before = a.engine->log().column("phi")[a.engine->log().rows() - 2];
  EXPECT_GT(std::fabs(phi_last), 0.5);
  EXPECT_LE(std::fabs(phi_before), 0.5);
  EXPECT_NE(r.reason.find("at t = " + std::to_string(r.t_end).substr(0, 4)), std::string::npos) << r.reason;
}

TEST(CartPoleStops, TrackLimit) {
  bb::CartPoleOptions o;
  o.params.g = 0.0;
  o.track_limit = 0.05;
  OpenLoop a(o, 1.0);
  const bb::RunResult r = a.engine->run(5.0);
  EXPECT_EQ(r.kind, bb::StopKind::StopRequested);
  EXPECT_EQ(r.reason.rfind("track limit: |x| = ", 0), 0u) << r.reason;
}

TEST(CartPoleWorlds, PlantsInOneProcessAndInThreadsAreIndependent) {
  auto run = [](double phi0) {
    bb::CartPoleOptions o;
    o.initial.phi = phi0;
    OpenLoop a(o);
    a.engine->run(0.3);
    return a.engine->log().column("phi");
  };
  const auto alone1 = run(0.05);
  const auto alone2 = run(-0.2);
  // Interleaved in one thread.
  bb::CartPoleOptions o1, o2;
  o1.initial.phi = 0.05;
  o2.initial.phi = -0.2;
  bb::CartPole p1(o1), p2(o2);
  std::vector<double> i1, i2;
  for (int k = 0; k < 301; ++k) {
    i1.push_back(p1.state().phi);
    i2.push_back(p2.state().phi);
    p1.step(0.0);
    p2.step(0.0);
  }
  EXPECT_EQ(i1, alone1);
  EXPECT_EQ(i2, alone2);
  // In parallel threads.
  std::vector<double> t1, t2;
  std::thread a([&] { t1 = run(0.05); });
  std::thread b([&] { t2 = run(-0.2); });
  a.join();
  b.join();
  EXPECT_EQ(t1, alone1);
  EXPECT_EQ(t2, alone2);
}
