// The cart-pole's generated URDF states its parameters, and loads as any
// mechanism does: a UrdfPlant of it is bb::CartPole.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "bb/multibody/multibody_plant.hpp"
#include "bb/multibody/urdf_loader.hpp"
#include "bb/presets/cartpole/cartpole.hpp"
#include "bb/presets/cartpole/cartpole_urdf.hpp"

namespace {
bb::CartPoleOptions with_params(const bb::CartPoleParams& p) {
  bb::CartPoleOptions o;
  o.params = p;
  return o;
}
}  // namespace

TEST(CartPoleUrdf, StatesTheParametersAsLinksAndJoints) {
  bb::CartPoleParams p;
  p.M = 0.7;
  p.m = 0.25;
  p.b = 0.15;
  p.l = 0.35;
  p.I = 0.0071;
  const bb::MultibodyModel m = bb::load_urdf(bb::cartpole_urdf(with_params(p)));
  EXPECT_EQ(m.root, "rail");
  ASSERT_EQ(m.links.size(), 3u);
  // Link indices as CartPolePlant's places number them.
  EXPECT_EQ(m.links[bb::kCartLink].name, "cart");
  EXPECT_EQ(m.links[bb::kPoleLink].name, "pole");
  EXPECT_DOUBLE_EQ(m.links[bb::kCartLink].inertial->mass, 0.7);
  const bb::Inertial& pole = *m.links[bb::kPoleLink].inertial;
  EXPECT_DOUBLE_EQ(pole.mass, 0.25);
  EXPECT_DOUBLE_EQ(pole.origin.xyz[2], 0.35);
  EXPECT_DOUBLE_EQ(pole.iyy, 0.0071);
  ASSERT_EQ(m.joints.size(), 2u);
  EXPECT_EQ(m.joints[0].name, "x");
  EXPECT_EQ(m.joints[0].type, bb::JointType::Prismatic);
  EXPECT_DOUBLE_EQ(m.joints[0].damping, 0.15);
  EXPECT_TRUE(std::isinf(m.joints[0].lower) && std::isinf(m.joints[0].upper));
  // The drive's bound is the plant's: Drake makes no actuator of effort 0.
  EXPECT_DOUBLE_EQ(m.joints[0].effort, with_params(p).max_force());
  EXPECT_EQ(m.joints[1].name, "phi");
  EXPECT_EQ(m.joints[1].type, bb::JointType::Continuous);
  EXPECT_EQ(m.joints[1].axis, (std::array<double, 3>{0.0, -1.0, 0.0}));
  EXPECT_EQ(m.transmissions, (std::vector<std::string>{"x"}));
}

TEST(CartPoleUrdf, StatesTheForceLimitAsTheSlidersEffort) {
  bb::CartPoleOptions o;
  o.force_limit = 12.5;
  const bb::MultibodyModel m = bb::load_urdf(bb::cartpole_urdf(o));
  EXPECT_DOUBLE_EQ(m.joints[0].effort, 12.5);
  EXPECT_NE(bb::cartpole_urdf(o).find("velocity=\"1000000\""), std::string::npos);  // divergence_bound, not 0
}

TEST(CartPoleUrdf, AMultibodyPlantOfItStepsExactlyAsBbCartPole) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.2;
  o.substeps = 2;
  bb::CartPole cartpole(o);
  bb::MultibodyPlantOptions mo;
  mo.shell.substeps = 2;
  mo.gravity = {0.0, 0.0, -o.params.g};
  mo.q0 = {{"phi", 0.2}};
  bb::MultibodyPlant generic(bb::load_urdf(bb::cartpole_urdf(o)), mo);
  ASSERT_EQ(generic.input_signals()[0].name, "x.effort");
  for (int k = 0; k < 2000; ++k) {
    const double force = 3.0 * std::sin(1e-3 * k);
    cartpole.step(force);
    generic.step({&force, 1});
  }
  std::vector<double> x(4);
  generic.get_state({x.data(), 4});  // x.q, phi.q, x.qd, phi.qd
  const bb::CartPoleState s = cartpole.state();
  EXPECT_EQ(s.x, x[0]);
  EXPECT_EQ(s.phi, x[1]);
  EXPECT_EQ(s.x_dot, x[2]);
  EXPECT_EQ(s.phi_dot, x[3]);
}
