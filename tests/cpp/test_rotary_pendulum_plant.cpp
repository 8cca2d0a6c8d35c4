// The rotary pendulum plant (the generated URDF on the ODE multibody plant,
// a DC motor on theta) against the workbook's linear model, and its ports,
// stop and closed loop. The nonlinear free response against the workbook's
// equations integrated by scipy is tests/python/test_rotary_pendulum.py.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <string>

#include "bb/block_api/engine.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum_model.hpp"

namespace {

using State = std::array<double, 4>;

// (state after one step of h - state) / h, the voltage applied as given.
State derivative(bb::RotaryPendulum& plant, const State& x, double voltage, double h) {
  plant.set_state(bb::Span<const double>(x.data(), 4));
  plant.step(bb::Span<const double>(&voltage, 1));
  State next{};
  plant.get_state(bb::Span<double>(next.data(), 4));
  State d{};
  for (std::size_t i = 0; i < 4; ++i) d[i] = (next[i] - x[i]) / h;
  return d;
}

TEST(RotaryPendulumPlant, NumericalLinearizationIsTheWorkbooksWithinOnePercent) {
  const double h = 1e-6, eps = 1e-6, du = 1e-3;
  bb::RotaryPendulumOptions o;
  o.dt = h;
  o.substeps = 1;
  bb::RotaryPendulum plant(o);
  const bb::RotaryPendulumLinearModel want = bb::rotary_pendulum_linear_model(o.params);
  for (std::size_t j = 0; j < 4; ++j) {
    State plus{}, minus{};
    plus[j] = eps;
    minus[j] = -eps;
    const State dp = derivative(plant, plus, 0.0, h), dm = derivative(plant, minus, 0.0, h);
    for (std::size_t i = 0; i < 4; ++i) {
      const double a = (dp[i] - dm[i]) / (2.0 * eps);
      EXPECT_NEAR(a, want.A[i][j], 0.01 * std::fabs(want.A[i][j]) + 1e-3) << "A[" << i << "][" << j << "]";
    }
  }
  const State dp = derivative(plant, State{}, du, h), dm = derivative(plant, State{}, -du, h);
  // One step's derivative is first order in h: the positions move by
  // B[2..3] h^2 / 2, read as B[0..1] ~ 5e-5 at h = 1e-6 s.
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR((dp[i] - dm[i]) / (2.0 * du), want.B[i], 0.01 * std::fabs(want.B[i]) + 1e-4) << "B[" << i << "]";
  }
  // The numbers themselves.
  EXPECT_NEAR(want.A[2][1], 149.2751, 1e-4);
  EXPECT_NEAR(want.B[3], 49.1493, 1e-4);
}

TEST(RotaryPendulumPlant, PortsAreThePresetsAndTheMotorInputIsClamped) {
  bb::RotaryPendulum plant(bb::RotaryPendulumOptions{});
  ASSERT_EQ(plant.state_size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(plant.state_signals()[i].name, bb::kRotaryPendulumState[i]);
  ASSERT_EQ(plant.input_size(), 1u);
  EXPECT_EQ(plant.input_signals()[0].name, "voltage");
  EXPECT_EQ(plant.input_signals()[0].unit, "V");
  EXPECT_EQ(plant.input_signals()[0].limit, 10.0);
  EXPECT_EQ(plant.state_signals()[1].unit, "rad");
  EXPECT_EQ(plant.state_signals()[3].unit, "rad/s");
}

TEST(RotaryPendulumPlant, BadOptionsNameWhatIsWrong) {
  bb::RotaryPendulumOptions o;
  o.params.Lp = -1.0;
  try {
    bb::RotaryPendulum plant(o);
    FAIL() << "Lp = -1 was accepted";
  } catch (const bb::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("Lp (pendulum length"), std::string::npos) << e.what();
  }
  bb::RotaryPendulumOptions limit;
  limit.alpha_limit = 0.0;
  EXPECT_THROW(bb::RotaryPendulum plant(limit), bb::ParameterError);
}

// LQR gain on the workbook's linear model, Q = diag(5, 1, 1, 1), R = 1
// (python-control's control.lqr; the same design as the Python test).
const std::vector<double> kLqr = {-2.23606798, 45.38113563, -1.9757694, 3.41280505};

struct Balance {
  bb::Diagram d;
  bb::RotaryPendulum* plant = nullptr;
  std::unique_ptr<bb::Engine> engine;
  explicit Balance(double alpha0) {
    bb::RotaryPendulumOptions o;
    o.initial[1] = alpha0;
    plant = &d.emplace<bb::RotaryPendulum>(o);
    bb::blocks::StateFeedbackOptions so;
    so.k = kLqr;
    so.state_ports = {"theta", "alpha", "theta_dot", "alpha_dot"};
    so.output_port = "voltage";
    auto& lqr = d.emplace<bb::blocks::StateFeedback>(so);
    for (const std::string& s : so.state_ports) d.connect(*plant, s, lqr, s);
    d.connect(lqr, "voltage", *plant, "voltage");
    engine = std::make_unique<bb::Engine>(d);
    engine->log_output(*plant, "alpha");
    engine->log_probe(*plant, "voltage_applied");
  }
};

TEST(RotaryPendulumPlant, LqrBalancesFromATenthOfARadianAndAFallStopsTheRun) {
  Balance held(0.1);
  EXPECT_EQ(held.engine->run(3.0).kind, bb::StopKind::Completed);
  State x{};
  held.plant->get_state(bb::Span<double>(x.data(), 4));
  EXPECT_LT(std::fabs(x[1]), 1e-3);

  Balance fallen(1.0);  // beyond what 10 V can catch
  const bb::RunResult r = fallen.engine->run(3.0);
  EXPECT_EQ(r.kind, bb::StopKind::StopRequested);
  EXPECT_NE(r.reason.find("alpha limit: |alpha| = "), std::string::npos) << r.reason;
}

}  // namespace
