// The rotary pendulum's step loop allocates nothing: counted at malloc, over
// an LQR closed loop with sensor noise and a disturbance at the tip.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "../../bench/alloc_counter.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum.hpp"

TEST(RotaryPendulumNoAllocation, ClosedLoopStepsAllocateNothing) {
  bb::Diagram d;
  bb::RotaryPendulumOptions o;
  o.initial[1] = 0.1;
  o.sensors[1].noise_std = 1e-3;
  bb::Disturbance tap;
  tap.kind = bb::DisturbanceKind::Impulse;
  tap.time = 0.05;
  tap.value = 1e-4;
  tap.at = "tip";
  o.disturbances.push_back(tap);
  auto& plant = d.emplace<bb::RotaryPendulum>(o);
  bb::blocks::StateFeedbackOptions so;
  so.k = {-2.23606798, 45.38113563, -1.9757694, 3.41280505};
  so.state_ports = {"theta", "alpha", "theta_dot", "alpha_dot"};
  so.output_port = "voltage";
  auto& lqr = d.emplace<bb::blocks::StateFeedback>(so);
  for (const std::string& s : so.state_ports) d.connect(plant, s, lqr, s);
  d.connect(lqr, "voltage", plant, "voltage");
  bb::Engine engine(d);
  engine.log_output(plant, "alpha");
  engine.log_probe(plant, "voltage_applied");
  engine.run_steps(10);  // warm-up
  const std::size_t a0 = bbbench::allocation_count();
  engine.run_steps(100);  // through the tap at 50 ms
  const std::size_t a1 = bbbench::allocation_count();
  engine.run_steps(1100);
  const std::size_t a2 = bbbench::allocation_count();
  EXPECT_EQ(a2 - a1, a1 - a0) << "the step loop allocated " << (a2 - a1) - (a1 - a0) << " times";
}
