// A kick between two steps (PlantShell::kick, what the viewer's buttons do) is
// the plant's own scheduled impulse at that step, bit for bit; an unknown place
// or a zero direction is a ParameterError naming it.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "bb/block_api/engine.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/blocks/pid.hpp"
#include "bb/presets/cartpole/cartpole.hpp"

namespace {
constexpr std::int64_t kKickStep = 200;

class KickAt : public bb::StepMonitor {
 public:
  explicit KickAt(bb::PlantShell& plant) : plant_(plant) {}
  bool after_step(std::int64_t step, double /*t*/) override {
    if (step + 1 == kKickStep) plant_.kick("tip", 0.05, {1.0, 0.0, 0.0});  // holds in step kKickStep
    return false;
  }

 private:
  bb::PlantShell& plant_;
};

// phi and the applied force of a PD-controlled cart-pole over 500 steps.
std::vector<double> run(const std::vector<bb::Disturbance>& disturbances, bool kick) {
  bb::Diagram d;
  bb::CartPoleOptions o;
  o.initial.phi = 0.05;
  o.disturbances = disturbances;
  auto& plant = d.emplace<bb::CartPole>(o);
  bb::blocks::PidOptions po;
  po.kp = 60;
  po.kd = 5;
  auto& pid = d.emplace<bb::blocks::Pid>(po);
  d.connect(plant, "phi", pid, "phi");
  d.connect(pid, "force", plant, "force");
  bb::Engine engine(d);
  engine.log_output(plant, "phi");
  engine.log_output(plant, "x");
  KickAt kicker(plant);
  engine.run_steps(500, kick ? &kicker : nullptr);
  const std::vector<double>& data = engine.log().data();
  return {data.begin(), data.begin() + static_cast<std::ptrdiff_t>(engine.log().rows() * engine.log().row_width())};
}
}  // namespace

TEST(CartPoleKick, IsTheScheduledImpulseAtThatStepBitForBit) {
  const double t = static_cast<double>(kKickStep) * 1e-3;
  const std::vector<double> scheduled = run({bb::tip_impulse(t, 0.05)}, false);
  const std::vector<double> kicked = run({}, true);
  const std::vector<double> calm = run({}, false);
  EXPECT_EQ(kicked, scheduled);
  EXPECT_NE(kicked, calm);
}

TEST(CartPoleKick, AnUnknownPlaceOrZeroDirectionIsNamed) {
  bb::CartPole plant(bb::CartPoleOptions{});
  EXPECT_THROW(
      {
        try {
          plant.kick("hat", 0.1, {1.0, 0.0, 0.0});
        } catch (const bb::ParameterError& e) {
          EXPECT_NE(std::string(e.what()).find("'hat'"), std::string::npos) << e.what();
          throw;
        }
      },
      bb::ParameterError);
  EXPECT_THROW(plant.kick("tip", 0.1, {0.0, 0.0, 0.0}), bb::ParameterError);
}
