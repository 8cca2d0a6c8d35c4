// The checks a MultibodyModel must pass before it is simulated, whoever
// built it (the URDF loader or a preset): bb::UrdfError naming
// model.source, the link or joint, and why.
#pragma once

#include "bb/multibody/multibody_model.hpp"

namespace bb {

// Links with <inertial>: mass finite and > 0, inertia finite and positive
// definite (the leading minor that fails is named). Joints: parent and child
// exist, every link but the root is the child of exactly one joint, the
// links form one tree from model.root, axes are non-zero, lower <= upper,
// damping, friction and effort >= 0. (Which joints are actuated is the
// plant's check: MultibodyPlant.)
void validate_model(const MultibodyModel& model);

}  // namespace bb
