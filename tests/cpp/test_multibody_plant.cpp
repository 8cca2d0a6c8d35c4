// The multibody plant: ports from the URDF, actuated joints, state layout,
// initial state by joint name, DC motors, places for disturbances.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "bb/block_api/parameter_error.hpp"
#include "bb/multibody/multibody_plant.hpp"
#include "bb/multibody/urdf_error.hpp"
#include "bb/multibody/urdf_loader.hpp"

namespace {

const std::string kData = BB_TEST_DATA_DIR "/urdf";

bb::MultibodyModel chain() { return bb::load_urdf(kData + "/chain.urdf"); }

std::string error_of(const bb::MultibodyModel& model, const bb::MultibodyPlantOptions& o) {
  try {
    bb::MultibodyPlant plant(model, o);
  } catch (const bb::UrdfError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no UrdfError";
  return "";
}

std::vector<std::string> names(const std::vector<bb::PlantSignal>& s) {
  std::vector<std::string> out;
  for (const auto& v : s) out.push_back(v.name);
  return out;
}

std::vector<double> state(const bb::PlantShell& p) {
  std::vector<double> x(p.state_size());
  p.get_state({x.data(), x.size()});
  return x;
}

#define EXPECT_HAS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

}  // namespace

TEST(MultibodyPlant, DefaultPortsAreEveryJointsQThenEveryQdAndTheTransmissionsEfforts) {
  bb::MultibodyPlant pendulum(bb::load_urdf(kData + "/pendulum.urdf"), {});
  EXPECT_EQ(names(pendulum.state_signals()), (std::vector<std::string>{"swing.q", "swing.qd"}));
  ASSERT_EQ(pendulum.input_size(), 1u);
  EXPECT_EQ(pendulum.input_signals()[0].name, "swing.effort");
  EXPECT_EQ(pendulum.input_signals()[0].unit, "N m");
  EXPECT_TRUE(std::isinf(pendulum.input_signals()[0].limit));

  bb::MultibodyPlantOptions o;
  o.actuators = std::vector<bb::ActuatorSpec>{{"elbow", "", NAN, {}}, {"x", "", NAN, {}}};
  bb::MultibodyPlant arm(chain(), o);
  EXPECT_EQ(names(arm.state_signals()),
            (std::vector<std::string>{"x.q", "shoulder.q", "elbow.q", "x.qd", "shoulder.qd", "elbow.qd"}));
  EXPECT_EQ(arm.state_signals()[0].unit, "m");
  EXPECT_EQ(arm.state_signals()[3].unit, "m/s");
  EXPECT_EQ(arm.state_signals()[4].unit, "rad/s");
  ASSERT_EQ(arm.input_size(), 2u);
  EXPECT_EQ(arm.input_signals()[0].name, "elbow.effort");
  EXPECT_EQ(arm.input_signals()[1].name, "x.effort");
  EXPECT_EQ(arm.input_signals()[1].unit, "N");
  EXPECT_DOUBLE_EQ(arm.input_signals()[1].limit, 20.0);  // chain.urdf: <limit effort="20">
  EXPECT_EQ(arm.joint_names(), (std::vector<std::string>{"x", "shoulder", "elbow"}));
}

TEST(MultibodyPlant, AnActuatedJointThatDoesNotExistOrIsFixedIsAUrdfErrorListingTheMovingJoints) {
  bb::MultibodyPlantOptions o;
  o.actuators = std::vector<bb::ActuatorSpec>{{"knee", "", NAN, {}}};
  EXPECT_HAS(error_of(chain(), o), kData + "/chain.urdf: actuated joint 'knee' does not exist; the moving joints "
                                           "are 'x', 'shoulder', 'elbow'");
  o.actuators = std::vector<bb::ActuatorSpec>{{"wrist", "", NAN, {}}};
  EXPECT_HAS(error_of(chain(), o), "actuated joint 'wrist' is a fixed joint; the moving joints are 'x', 'shoulder'");
  bb::MultibodyModel m = chain();
  m.transmissions = {"ghost"};
  EXPECT_HAS(error_of(m, {}), "actuated joint 'ghost' does not exist");
}

TEST(MultibodyPlant, InitialStateByJointNameAndUnknownNamesAreErrors) {
  bb::MultibodyPlantOptions o;
  o.q0 = {{"shoulder", 0.3}, {"x", -0.1}};
  o.qd0 = {{"elbow", 2.0}};
  bb::MultibodyPlant arm(chain(), o);
  EXPECT_EQ(arm.shell_options().initial, (std::vector<double>{-0.1, 0.3, 0.0, 0.0, 0.0, 2.0}));
  const std::vector<double> x = state(arm);
  EXPECT_NEAR(x[1], 0.3, 1e-12);
  EXPECT_NEAR(x[5], 2.0, 1e-9);
  o.q0 = {{"knee", 1.0}};
  EXPECT_HAS(error_of(chain(), o), "q0: joint 'knee' does not exist");
}

TEST(MultibodyPlant, APresetLayoutNamesAndOrdersTheState) {
  bb::MultibodyPlantOptions o;
  o.layout = {{"x", false, "x"}, {"x", true, "x_dot"}, {"shoulder", false, "a"}, {"shoulder", true, "a_dot"},
              {"elbow", false, "b"}, {"elbow", true, "b_dot"}};
  o.q0 = {{"shoulder", 0.2}};
  bb::MultibodyPlant arm(chain(), o);
  EXPECT_EQ(names(arm.state_signals()), (std::vector<std::string>{"x", "x_dot", "a", "a_dot", "b", "b_dot"}));
  EXPECT_NEAR(state(arm)[2], 0.2, 1e-12);
  o.layout.pop_back();
  EXPECT_HAS(error_of(chain(), o), "the state layout has 5 values; it must name every moving joint's q and qd (6)");
}

TEST(MultibodyPlant, ADcMotorSpinsAFlywheelUpToVOverKmWithTimeConstantJRmOverKmSquared) {
  // A disc on a vertical axis through its centre: gravity does nothing.
  const std::string wheel =
      "<robot name='wheel'><link name='base'/><link name='disc'><inertial><mass value='0.1'/>"
      "<inertia ixx='1e-4' ixy='0' ixz='0' iyy='1e-4' iyz='0' izz='2e-4'/></inertial></link>"
      "<joint name='spin' type='continuous'><parent link='base'/><child link='disc'/><axis xyz='0 0 1'/></joint>"
      "</robot>";
  const double km = 0.042, rm = 8.4, j = 2e-4, volts = 5.0;
  bb::MultibodyPlantOptions o;
  o.actuators = std::vector<bb::ActuatorSpec>{{"spin", "voltage", NAN, bb::DcMotor{km, rm, 10.0}}};
  o.shell.dt = 1e-3;
  o.shell.substeps = 10;
  bb::MultibodyPlant plant(bb::load_urdf(wheel), o);
  EXPECT_EQ(plant.input_signals()[0].name, "voltage");
  EXPECT_EQ(plant.input_signals()[0].unit, "V");
  EXPECT_DOUBLE_EQ(plant.input_signals()[0].limit, 10.0);
  const double tau = j * rm / (km * km);  // 0.952 s
  for (int k = 0; k < 1000; ++k) plant.step({&volts, 1});
  const double expected = volts / km * (1.0 - std::exp(-1.0 / tau));
  EXPECT_NEAR(state(plant)[1] / expected, 1.0, 1e-3);
}

TEST(MultibodyPlant, DisturbancesResolveAtLinksAndNamedPlaces) {
  bb::MultibodyPlantOptions o;
  o.places = {{"tip", "forearm", {0.0, 0.0, 0.3}}};
  bb::MultibodyPlant arm(chain(), o);
  const bb::Place tip = arm.resolve_place("tip");
  EXPECT_EQ(tip.link, *arm.physics().find_link("forearm"));
  EXPECT_DOUBLE_EQ(tip.point[2], 0.3);
  EXPECT_EQ(arm.resolve_place("tool").link, *arm.physics().find_link("tool"));
  try {
    arm.resolve_place("elbow");
    ADD_FAILURE() << "resolved a joint as a place";
  } catch (const bb::ParameterError& e) {
    EXPECT_HAS(e.what(), "'elbow' is neither a link nor a place of this plant (known: 'tip', 'rail', 'cart', 'arm', "
                         "'forearm', 'tool')");
  }
}
