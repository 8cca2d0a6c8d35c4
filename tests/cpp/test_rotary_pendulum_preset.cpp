// The rotary pendulum preset's schema and URDF generator: the issue's
// QUBE-Servo 2 values, range checks naming the parameter, and the shipped
// URDF being the generator's output for the defaults.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "bb/block_api/parameter_error.hpp"
#include "bb/multibody/urdf_loader.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum_model.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum_params.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum_urdf.hpp"

namespace {

TEST(RotaryPendulumSchema, DefaultsAreTheQubeServo2s) {
  const bb::RotaryPendulumParams p;
  EXPECT_EQ(p.Rm, 8.4);
  EXPECT_EQ(p.km, 0.042);
  EXPECT_EQ(p.mr, 0.095);
  EXPECT_EQ(p.Lr, 0.085);
  EXPECT_EQ(p.Dr, 0.0015);
  EXPECT_EQ(p.mp, 0.024);
  EXPECT_EQ(p.Lp, 0.129);
  EXPECT_EQ(p.Dp, 0.0005);
  EXPECT_EQ(p.g, 9.81);
  EXPECT_EQ(p.voltage_limit, 10.0);
  EXPECT_DOUBLE_EQ(p.Jr(), 0.095 * 0.085 * 0.085 / 12.0);
  EXPECT_DOUBLE_EQ(p.Jp(), 0.024 * 0.129 * 0.129 / 12.0);
  EXPECT_NO_THROW(p.validate());
}

TEST(RotaryPendulumSchema, EveryRowNamesADistinctFieldWithItsDefaultInRange) {
  std::set<std::string> names;
  bb::RotaryPendulumParams p;
  for (const bb::RotaryPendulumParameter& row : bb::rotary_pendulum_schema()) {
    EXPECT_TRUE(names.insert(row.name).second) << row.name;
    EXPECT_LE(row.lower, row.default_value) << row.name;
    EXPECT_GE(row.upper, row.default_value) << row.name;
    EXPECT_EQ(p.*row.field, row.default_value) << row.name;
    p.*row.field = -1.0;  // each row owns its own field: only it changes
  }
  for (const bb::RotaryPendulumParameter& row : bb::rotary_pendulum_schema()) EXPECT_EQ(p.*row.field, -1.0);
}

TEST(RotaryPendulumSchema, OutOfRangeNamesTheParameterItsUnitAndTheRange) {
  for (const bb::RotaryPendulumParameter& row : bb::rotary_pendulum_schema()) {
    for (const double bad : {row.lower - 1.0, std::nan(""), row.upper * 2.0}) {
      if (std::isinf(bad)) continue;  // an upper bound of inf has nothing above it
      bb::RotaryPendulumParams p;
      p.*row.field = bad;
      try {
        p.validate();
        ADD_FAILURE() << row.name << " = " << bad << " was accepted";
      } catch (const bb::ParameterError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("RotaryPendulum"), std::string::npos) << what;
        EXPECT_NE(what.find(std::string(row.name) + " ("), std::string::npos) << what;
        EXPECT_NE(what.find(row.unit), std::string::npos) << what;
        EXPECT_NE(what.find("a value in ["), std::string::npos) << what;
      }
    }
  }
  bb::RotaryPendulumParams none;
  none.voltage_limit = std::numeric_limits<double>::infinity();  // no clamp is allowed
  EXPECT_NO_THROW(none.validate());
}

TEST(RotaryPendulumModel, LinearModelIsTheWorkbooks) {
  const bb::RotaryPendulumLinearModel lm = bb::rotary_pendulum_linear_model(bb::RotaryPendulumParams{});
  EXPECT_NEAR(lm.A[2][1], 149.2751, 1e-4);
  EXPECT_NEAR(lm.A[3][1], 261.6091, 1e-4);
  EXPECT_EQ(lm.B[0], 0.0);
  EXPECT_EQ(lm.B[1], 0.0);
  EXPECT_NEAR(lm.B[2], 49.7275, 1e-4);
  EXPECT_NEAR(lm.B[3], 49.1493, 1e-4);
  // The velocity columns: damping Dr plus the motor's back-emf km^2/Rm on
  // theta, Dp on alpha, each through the inverse mass matrix (whose rows
  // are B / (km/Rm) for theta's column).
  const double d_theta = 0.0015 + 0.042 * 0.042 / 8.4;
  EXPECT_NEAR(lm.A[2][2], -lm.B[2] / (0.042 / 8.4) * d_theta, 1e-12);
  EXPECT_NEAR(lm.A[3][2], -lm.B[3] / (0.042 / 8.4) * d_theta, 1e-12);
  EXPECT_NEAR(lm.A[2][3] / lm.A[2][1], -0.0005 / (0.024 * 0.129 * 9.81 / 2.0), 1e-12);
  EXPECT_EQ(lm.A[0][2], 1.0);
  EXPECT_EQ(lm.A[1][3], 1.0);
}

TEST(RotaryPendulumUrdf, CarriesTheParametersExactly) {
  bb::RotaryPendulumParams p;
  p.Lr = 0.1;
  p.Dp = 0.00123;
  const std::string urdf = bb::rotary_pendulum_urdf(p);
  EXPECT_NE(urdf.find("<origin xyz=\"0.1 0 0\" rpy=\"0 0 0\"/>"), std::string::npos) << urdf;
  EXPECT_NE(urdf.find("<dynamics damping=\"0.00123\" friction=\"0\"/>"), std::string::npos) << urdf;
  EXPECT_NE(urdf.find("<joint name=\"theta\" type=\"continuous\">"), std::string::npos);
  EXPECT_NE(urdf.find("<joint name=\"alpha\" type=\"continuous\">"), std::string::npos);
  p.mp = 0.0;
  EXPECT_THROW(bb::rotary_pendulum_urdf(p), bb::ParameterError);
}

TEST(RotaryPendulumUrdf, TheLoaderReadsTheMechanismTheParametersDescribe) {
  const bb::RotaryPendulumParams p;
  const bb::MultibodyModel m = bb::load_urdf(bb::rotary_pendulum_urdf(p));
  EXPECT_EQ(m.name, "qube_servo2");
  EXPECT_EQ(m.root, "base");
  ASSERT_EQ(m.joints.size(), 2u);
  const bb::JointSpec& theta = m.joints[0];
  const bb::JointSpec& alpha = m.joints[1];
  EXPECT_EQ(theta.name, "theta");
  EXPECT_EQ(theta.type, bb::JointType::Continuous);
  EXPECT_EQ(theta.axis, (std::array<double, 3>{0.0, 0.0, 1.0}));  // the motor axis, up
  EXPECT_EQ(theta.damping, p.Dr);
  EXPECT_EQ(alpha.name, "alpha");
  EXPECT_EQ(alpha.parent, "arm");
  EXPECT_EQ(alpha.axis, (std::array<double, 3>{1.0, 0.0, 0.0}));  // along the arm, out of the motor
  EXPECT_EQ(alpha.origin.xyz, (std::array<double, 3>{p.Lr, 0.0, 0.0}));
  EXPECT_EQ(alpha.damping, p.Dp);
  EXPECT_EQ(m.transmissions, std::vector<std::string>{"theta"});
  for (const bb::LinkSpec& link : m.links) {
    if (link.name == "arm") {
      ASSERT_TRUE(link.inertial);
      EXPECT_EQ(link.inertial->mass, p.mr);
      EXPECT_EQ(link.inertial->origin.xyz, (std::array<double, 3>{0.0, 0.0, 0.0}));  // COM on the motor axis
      EXPECT_DOUBLE_EQ(link.inertial->izz, p.Jr());
    } else if (link.name == "pendulum") {
      ASSERT_TRUE(link.inertial);
      EXPECT_EQ(link.inertial->mass, p.mp);
      EXPECT_EQ(link.inertial->origin.xyz, (std::array<double, 3>{0.0, 0.0, p.Lp / 2.0}));
      EXPECT_DOUBLE_EQ(link.inertial->ixx, p.Jp());  // about the swing axis
      EXPECT_DOUBLE_EQ(link.inertial->iyy, p.Jp());  // a rod: the same across it
      EXPECT_GT(link.inertial->izz, 0.0);
      EXPECT_LT(link.inertial->izz, 1e-2 * p.Jp());  // its own axis: small, positive
    }
  }
}

TEST(RotaryPendulumUrdf, TheShippedFileIsTheGeneratorsOutputForTheDefaults) {
  std::ifstream in(BB_SOURCE_DIR "/python/blockbridge/plants/qube_servo2.urdf");
  ASSERT_TRUE(in) << "python/blockbridge/plants/qube_servo2.urdf is missing";
  std::stringstream shipped;
  shipped << in.rdbuf();
  EXPECT_EQ(shipped.str(), bb::rotary_pendulum_urdf(bb::RotaryPendulumParams{}))
      << "regenerate python/blockbridge/plants/qube_servo2.urdf from bb::rotary_pendulum_urdf "
         "(python: bb.RotaryPendulum.default_urdf())";
}

}  // namespace
