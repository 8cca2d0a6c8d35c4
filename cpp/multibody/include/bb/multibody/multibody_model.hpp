// A mechanism as plain data, the way a description file (URDF) states it:
// links with their inertia, joints with their frames, axes, damping and
// limits, and which joints an actuator drives. No ODE and no urdfdom types
// here: the loader fills it, the ODE world is built from it, presets may
// build one directly.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace bb {

// A rigid transform: translation, then rotation as a unit quaternion
// (w, x, y, z). URDF's rpy is converted by the loader.
struct Pose {
  std::array<double, 3> xyz{0.0, 0.0, 0.0};
  std::array<double, 4> quat{1.0, 0.0, 0.0, 0.0};
};

struct Inertial {
  double mass = 0.0;  // kg
  Pose origin;        // the centre of mass frame, in the link's frame
  // Inertia about the centre of mass, in the `origin` frame, kg m^2.
  double ixx = 0.0, ixy = 0.0, ixz = 0.0, iyy = 0.0, iyz = 0.0, izz = 0.0;
};

struct LinkSpec {
  std::string name;
  std::optional<Inertial> inertial;  // none: a massless frame
};

enum class JointType { Revolute, Continuous, Prismatic, Fixed };

struct JointSpec {
  std::string name;
  JointType type = JointType::Fixed;
  std::string parent;  // link names
  std::string child;
  Pose origin;  // the joint frame (= the child link's frame at q = 0), in the parent link's frame
  std::array<double, 3> axis{1.0, 0.0, 0.0};  // unit, in the joint frame
  double damping = 0.0;   // viscous, N s/m or N m s/rad
  double friction = 0.0;  // Coulomb, N or N m
  double effort = std::numeric_limits<double>::infinity();  // actuator clamp, N or N m
  double lower = -std::numeric_limits<double>::infinity();  // joint stop, m or rad
  double upper = std::numeric_limits<double>::infinity();
};

struct MultibodyModel {
  std::string name;    // the robot's name
  std::string source;  // where it came from, for messages: a path or "<URDF text>"
  std::vector<LinkSpec> links;
  std::vector<JointSpec> joints;
  std::string root;  // the root link, welded to the world
  // Joints named by <transmission> elements, in document order.
  std::vector<std::string> transmissions;
};

}  // namespace bb
