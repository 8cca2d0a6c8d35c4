// The generic plant shell on a physics of its own: a unit point mass on a
// line (one link "body", places "body" and "nose"), integrated exactly, that
// records every advance() the shell makes. What the shell decides (inputs,
// loads, stops, messages) is checked against what was recorded.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "bb/block_api/diagram.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/plant_shell/plant_shell.hpp"

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Advance {
  std::vector<double> u;
  std::vector<bb::Load> loads;
};

class PointMass : public bb::PlantShell {
 public:
  explicit PointMass(bb::PlantShellOptions o, std::string name = "mass")
      : bb::PlantShell({{"q", "m"}, {"qd", "m/s"}}, {{"push", "N", 2.0}, {"brake", "N", kInf}}, std::move(o),
                       std::move(name)) {
    check_disturbances();
  }
  void get_state(bb::Span<double> x) const override {
    x[0] = q_;
    x[1] = qd_;
  }
  void set_state(bb::Span<const double> x) override {
    check_state(x);
    q_ = x[0];
    qd_ = x[1];
  }
  bb::Place resolve_place(const std::string& at) const override {
    if (at == "body") return {0, {0.0, 0.0, 0.0}};
    if (at == "nose") return {0, {0.5, 0.0, 0.0}};
    throw bb::ParameterError(owner(), "at", "'" + at + "' is not a place (body, nose)");
  }
  std::vector<Advance> advances;

 protected:
  void advance(const double* u, const bb::Load* loads, std::size_t n) override {
    advances.push_back({{u[0], u[1]}, std::vector<bb::Load>(loads, loads + n)});
    double a = u[0] + u[1];
    for (std::size_t i = 0; i < n; ++i) a += loads[i].force[0];
    const double dt = shell_options().dt;
    q_ += qd_ * dt + 0.5 * a * dt * dt;
    qd_ += a * dt;
  }

 private:
  double q_ = 0.0, qd_ = 0.0;
};

// Outputs "push" and "brake": given values from step `from` on, zero before.
class Command : public bb::Block {
 public:
  Command(double push, double brake, std::int64_t from = 0)
      : bb::Block("command"), push_(push), brake_(brake), from_(from) {
    declare_output("push", 1);
    declare_output("brake", 1);
  }
  void outputs(bb::Context& ctx, const bb::Inputs&, const bb::Outputs& y) override {
    const bool on = ctx.step() >= from_;
    y[0][0] = on ? push_ : 0.0;
    y[1][0] = on ? brake_ : 0.0;
  }

 private:
  double push_, brake_;
  std::int64_t from_;
};

struct Loop {
  bb::Diagram d;
  PointMass* plant = nullptr;
  std::unique_ptr<bb::Engine> engine;
  Loop(const bb::PlantShellOptions& o, double push, double brake, std::int64_t from = 0) {
    plant = &d.emplace<PointMass>(o);
    auto& cmd = d.emplace<Command>(push, brake, from);
    d.connect(cmd, "push", *plant, "push");
    d.connect(cmd, "brake", *plant, "brake");
    engine = std::make_unique<bb::Engine>(d, bb::EngineOptions{o.dt});
    engine->log_output(*plant, "q", "q");
    engine->log_probe(*plant, "push_applied", "push");
    engine->log_probe(*plant, "brake_applied", "brake");
  }
};

bb::Disturbance disturbance(bb::DisturbanceKind kind, double time, double value, const char* at,
                            double duration = kInf) {
  bb::Disturbance d;
  d.kind = kind;
  d.time = time;
  d.value = value;
  d.duration = duration;
  d.at = at;
  return d;
}

std::string parameter_error(const bb::PlantShellOptions& o) {
  try {
    PointMass plant(o);
  } catch (const bb::ParameterError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(PlantShell, PortsAndProbesFollowTheSpec) {
  PointMass plant({});
  ASSERT_EQ(plant.output_ports().size(), 2u);
  EXPECT_EQ(plant.output_ports()[0].name, "q");
  EXPECT_EQ(plant.output_ports()[1].name, "qd");
  ASSERT_EQ(plant.input_ports().size(), 2u);
  EXPECT_EQ(plant.input_ports()[0].name, "push");
  EXPECT_FALSE(plant.input_ports()[0].direct_feedthrough);
  ASSERT_EQ(plant.probes().size(), 2u);
  EXPECT_EQ(plant.probes()[0].name, "push_applied");
  EXPECT_EQ(plant.probes()[1].name, "brake_applied");
  EXPECT_EQ(plant.state_index("qd"), 1u);
  EXPECT_EQ(plant.input_index("brake"), 1u);
  try {
    plant.state_index("theta");
    ADD_FAILURE();
  } catch (const bb::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("(q, qd)"), std::string::npos) << e.what();
  }
}

TEST(PlantShell, EachInputIsClampedToItsOwnLimitAndProbed) {
  bb::PlantShellOptions o;
  Loop loop(o, 5.0, -7.0);
  ASSERT_EQ(loop.engine->run_steps(3).kind, bb::StopKind::Completed);
  EXPECT_EQ(loop.engine->log().column("push"), (std::vector<double>{2.0, 2.0, 2.0}));
  EXPECT_EQ(loop.engine->log().column("brake"), (std::vector<double>{-7.0, -7.0, -7.0}));
  ASSERT_EQ(loop.plant->advances.size(), 2u);  // 3 rows, 2 advances: the last row is where the plant ends
  EXPECT_EQ(loop.plant->advances[0].u, (std::vector<double>{2.0, -7.0}));
}

TEST(PlantShell, ImpulsesActOverOnePlantStepAndForcesOverTheirWindow) {
  bb::PlantShellOptions o;
  o.dt = 0.01;
  o.disturbances = {disturbance(bb::DisturbanceKind::Impulse, 0.02, 0.3, "nose"),
                    disturbance(bb::DisturbanceKind::Force, 0.03, 1.5, "body", 0.02)};
  o.disturbances[0].direction = {0.0, 3.0, 4.0};  // normalized: (0, 0.6, 0.8)
  Loop loop(o, 0.0, 0.0);
  ASSERT_EQ(loop.engine->run_steps(7).kind, bb::StopKind::Completed);
  const auto& adv = loop.plant->advances;
  ASSERT_EQ(adv.size(), 6u);  // 7 rows
  const std::vector<std::size_t> counts = {0, 0, 1, 1, 1, 0};
  for (std::size_t k = 0; k < adv.size(); ++k) EXPECT_EQ(adv[k].loads.size(), counts[k]) << "step " << k;
  const bb::Load& kick = adv[2].loads[0];
  EXPECT_EQ(kick.point, (std::array<double, 3>{0.5, 0.0, 0.0}));
  EXPECT_NEAR(kick.force[1], 0.6 * 0.3 / 0.01, 1e-12);  // N s over one step: value / dt
  EXPECT_NEAR(kick.force[2], 0.8 * 0.3 / 0.01, 1e-12);
  EXPECT_EQ(kick.force[0], 0.0);
  for (std::size_t k : {3u, 4u}) EXPECT_EQ(adv[k].loads[0].force, (std::array<double, 3>{1.5, 0.0, 0.0}));
}

TEST(PlantShell, DisturbancesOnOnePointAreSummedIntoOneLoad) {
  bb::PlantShellOptions o;
  o.disturbances = {disturbance(bb::DisturbanceKind::Force, 0.0, 1.0, "body"),
                    disturbance(bb::DisturbanceKind::Force, 0.0, 0.25, "nose"),
                    disturbance(bb::DisturbanceKind::Force, 0.0, 2.0, "body")};
  Loop loop(o, 0.0, 0.0);
  loop.engine->run_steps(2);  // one advance
  const auto& loads = loop.plant->advances.at(0).loads;
  ASSERT_EQ(loads.size(), 2u);
  EXPECT_EQ(loads[0].force[0], 3.0);
  EXPECT_EQ(loads[1].point[0], 0.5);
  EXPECT_EQ(loads[1].force[0], 0.25);
}

TEST(PlantShell, AsymmetricAndSymmetricStopsSayWhichAndWhen) {
  bb::PlantShellOptions o;
  o.initial = {0.0, 1.0};  // q = t m
  o.stops = {bb::StopBound{0, -1.0, 0.0105, ""}};
  Loop asymmetric(o, 0.0, 0.0);
  const bb::RunResult r = asymmetric.engine->run(1.0);
  ASSERT_EQ(r.kind, bb::StopKind::StopRequested);
  EXPECT_EQ(r.reason, "q limit: q = 0.011 m outside [-1, 0.0105] m at t = 0.011 s");

  o.stops = {bb::StopBound{1, -kInf, kInf, "speed"}, bb::StopBound{0, -0.0105, 0.0105, "travel"}};
  Loop symmetric(o, 0.0, 0.0);
  EXPECT_EQ(symmetric.engine->run(1.0).reason, "travel limit: |q| = 0.011 m > 0.0105 m at t = 0.011 s");
}

TEST(PlantShell, ANonFiniteInputIsNeverAppliedAndNamed) {
  Loop loop({}, std::nan(""), 0.0, 2);
  try {
    loop.engine->run_steps(5);
    ADD_FAILURE() << "a NaN input ran";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("plant 'mass': input 'push' is nan at t = 0.002 s; a non-finite input "
                                         "is never applied to the physics"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(loop.plant->advances.size(), 2u);
}

TEST(PlantShell, AnInputBeyondMaxInputDivergesUnapplied) {
  bb::PlantShellOptions o;
  o.divergence_bound = 100.0;  // max_input() by default
  Loop loop(o, 0.0, -250.0, 1);
  const bb::RunResult r = loop.engine->run_steps(5);
  ASSERT_EQ(r.kind, bb::StopKind::StopRequested);
  EXPECT_EQ(r.reason.rfind("diverged: |brake| = 250 N exceeds 100 N at t = 0.001 s", 0), 0u) << r.reason;
  EXPECT_EQ(loop.plant->advances.size(), 1u);
}

TEST(PlantShell, OptionsAreCheckedNamingThePlantAndTheItem) {
  bb::PlantShellOptions o;
  o.initial = {1.0};
  EXPECT_NE(parameter_error(o).find("plant 'mass': parameter 'initial': needs 2 values (q, qd), got 1"),
            std::string::npos)
      << parameter_error(o);
  o = {};
  o.sensors = {bb::SensorModel{}, bb::SensorModel{-1.0, 0.0}};
  EXPECT_NE(parameter_error(o).find("'sensors.qd.noise_std'"), std::string::npos) << parameter_error(o);
  o = {};
  o.dt = 0.0;
  EXPECT_NE(parameter_error(o).find("'dt (plant step, s)'"), std::string::npos) << parameter_error(o);
  o = {};
  o.substeps = 0;
  EXPECT_NE(parameter_error(o).find("'substeps'"), std::string::npos) << parameter_error(o);
  o = {};
  o.divergence_bound = kInf;
  EXPECT_NE(parameter_error(o).find("'divergence_bound'"), std::string::npos) << parameter_error(o);
  o = {};
  o.disturbances = {disturbance(bb::DisturbanceKind::Force, 0.0, 1.0, "body")};
  o.disturbances[0].direction = {0.0, 0.0, 0.0};
  EXPECT_NE(parameter_error(o).find("'disturbances[0].direction': (0, 0, 0) has no direction"), std::string::npos)
      << parameter_error(o);
  o.disturbances[0].direction = {1.0, 0.0, 0.0};
  o.disturbances[0].at = "tail";
  EXPECT_NE(parameter_error(o).find("'tail' is not a place (body, nose)"), std::string::npos) << parameter_error(o);
  o = {};
  o.stops = {bb::StopBound{2, -1.0, 1.0, "x"}};
  EXPECT_NE(parameter_error(o).find("'stops[0].signal'"), std::string::npos) << parameter_error(o);
}

TEST(PlantShell, StateAndStepOutsideADiagram) {
  PointMass plant({});
  const double x[2] = {1.0, 2.0};
  plant.set_state(bb::Span<const double>(x, 2));
  const double u[2] = {100.0, 0.0};  // no clamp outside a diagram
  plant.step(bb::Span<const double>(u, 2));
  double out[2];
  plant.get_state(bb::Span<double>(out, 2));
  EXPECT_NEAR(out[1], 2.0 + 100.0 * 1e-3, 1e-12);
  EXPECT_NEAR(out[0], 1.0 + 2.0 * 1e-3 + 0.5 * 100.0 * 1e-6, 1e-12);
  const double one[1] = {1.0};
  EXPECT_THROW(plant.step(bb::Span<const double>(one, 1)), bb::ParameterError);
  const double huge[2] = {std::nan(""), 0.0};
  try {
    plant.step(bb::Span<const double>(huge, 2));
    ADD_FAILURE();
  } catch (const bb::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'push'"), std::string::npos) << e.what();
  }
  const double bad[2] = {0.0, 1e300};
  try {
    plant.set_state(bb::Span<const double>(bad, 2));
    ADD_FAILURE();
  } catch (const bb::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'state.qd'"), std::string::npos) << e.what();
  }
}
