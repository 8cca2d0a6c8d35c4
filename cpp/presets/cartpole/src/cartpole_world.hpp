// The ODE world of one hand-written cart-pole: a cart on a slider along x,
// a pendulum on a hinge at the cart's centre, built from the parameters.
#pragma once

#include <ode/ode.h>

#include <memory>

#include "bb/cartpole_params.hpp"

namespace bb {

// The hinge axis is -y, so a positive rotation about it tilts the
// pendulum's +z axis towards -x: phi > 0 leans towards -x.
constexpr double kCartPoleHingeAxis[3] = {0.0, -1.0, 0.0};

struct CartPoleWorld {
  // Creates the world, both bodies and both joints, upright at rest.
  explicit CartPoleWorld(const CartPoleParams& p);
  ~CartPoleWorld();
  CartPoleWorld(const CartPoleWorld&) = delete;
  CartPoleWorld& operator=(const CartPoleWorld&) = delete;

  dWorldID world = nullptr;
  // ODE's default step-threading object is shared by every world and is not
  // thread safe; each world gets its own so plants can step in parallel.
  dThreadingImplementationID threading = nullptr;
  dBodyID cart = nullptr;
  dBodyID pendulum = nullptr;  // at its centre of mass, l from the pivot
  dJointID slider = nullptr;
  dJointID hinge = nullptr;
};

// Takes a world ODE failed in mid-step: it is never stepped nor freed again
// (destroying it trips another of ODE's assertions).
void keep_failed_world(std::unique_ptr<CartPoleWorld> world);

}  // namespace bb
