// Closed loops on the ODE plant with the built-in C++ blocks.
#include <gtest/gtest.h>

#include <cmath>

#include "bb/block_api/engine.hpp"
#include "bb/blocks/low_pass.hpp"
#include "bb/blocks/pid.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/presets/cartpole/cartpole.hpp"

namespace {
struct Trajectory {
  bb::RunResult result;
  std::vector<double> t, x, phi;
};

// plant.phi -> PID -> low-pass -> plant.force, as in the seed's diagram.
Trajectory run_pid(double kp, double ki, double kd, double lpf_hz, const bb::CartPoleOptions& plant_options,
                   double duration) {
  bb::Diagram d;
  auto& plant = d.emplace<bb::CartPole>(plant_options);
  bb::blocks::PidOptions po;
  po.kp = kp;
  po.ki = ki;
  po.kd = kd;
  auto& pid = d.emplace<bb::blocks::Pid>(po);
  bb::blocks::LowPassOptions lo;
  lo.cutoff_hz = lpf_hz;
  auto& lpf = d.emplace<bb::blocks::LowPass>(lo);
  d.connect(plant, "phi", pid, "phi");
  d.connect(pid, "force", lpf, "u");
  d.connect(lpf, "y", plant, "force");
  bb::Engine engine(d);
  engine.log_output(plant, "phi", "phi");
  engine.log_output(plant, "x", "x");
  Trajectory tr;
  tr.result = engine.run(duration);
  tr.t = engine.log().time();
  tr.phi = engine.log().column("phi");
  tr.x = engine.log().column("x");
  return tr;
}

// Last time |phi| exceeded `bound`.
double last_excursion(const Trajectory& tr, double bound) {
  double last = 0.0;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    if (std::fabs(tr.phi[k]) > bound) last = tr.t[k];
  }
  return last;
}
}  // namespace

TEST(CartPoleControl, TutorialPidWithLowPassBalancesFromPointOneRadian) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.1;
  o.phi_limit = 1.0;
  const Trajectory tr = run_pid(100, 1, 20, 20, o, 10.0);
  EXPECT_EQ(tr.result.kind, bb::StopKind::Completed);
  EXPECT_LT(last_excursion(tr, 0.01), 1.0);
  EXPECT_LT(std::fabs(tr.phi.back()), 1e-3);
}

TEST(CartPoleControl, PidWithLowPassRejectsATipImpulse) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.1;
  o.phi_limit = 1.0;
  o.disturbances.push_back(bb::tip_impulse(2.0, 1.0));
  // cartpole_sim's default gains: the tutorials' Kp, Kd with Ki = 20 (with
  // Ki = 1 the offset that balances the cart's friction after so large a
  // kick decays over ~100 s).
  const Trajectory tr = run_pid(100, 20, 20, 20, o, 10.0);
  EXPECT_EQ(tr.result.kind, bb::StopKind::Completed);
  double peak = 0.0;
  for (std::size_t k = 2000; k < tr.t.size(); ++k) peak = std::max(peak, std::fabs(tr.phi[k]));
  EXPECT_GT(peak, 0.1);                        // the impulse really knocked it
  EXPECT_LT(last_excursion(tr, 0.01), 5.0);    // back under 0.01 rad within 3 s
}

TEST(CartPoleControl, TutorialLqrGainBalancesAndCentresTheCart) {
  bb::Diagram d;
  bb::CartPoleOptions o;
  o.initial.phi = 0.1;
  o.phi_limit = 1.0;
  auto& plant = d.emplace<bb::CartPole>(o);
  bb::blocks::StateFeedbackOptions so;
  so.k = {-70.7107, -37.8345, 105.5298, 20.9238};  // CTMS, Q = diag(5000,0,100,0), R = 1
  auto& lqr = d.emplace<bb::blocks::StateFeedback>(so, "lqr");
  for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) d.connect(plant, s, lqr, s);
  d.connect(lqr, "force", plant, "force");
  bb::Engine engine(d);
  engine.log_output(plant, "phi", "phi");
  engine.log_output(plant, "x", "x");
  const bb::RunResult r = engine.run(10.0);
  EXPECT_EQ(r.kind, bb::StopKind::Completed);
  EXPECT_LT(std::fabs(engine.log().column("phi").back()), 1e-6);
  EXPECT_LT(std::fabs(engine.log().column("x").back()), 1e-6);
}

TEST(CartPoleControl, SameConfigurationGivesIdenticalLogs) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.1;
  o.sensors[2].noise_std = 1e-3;
  o.seed = 7;
  const Trajectory a = run_pid(100, 10, 20, 20, o, 2.0);
  const Trajectory b = run_pid(100, 10, 20, 20, o, 2.0);
  EXPECT_EQ(a.phi, b.phi);
  EXPECT_EQ(a.x, b.x);
}
