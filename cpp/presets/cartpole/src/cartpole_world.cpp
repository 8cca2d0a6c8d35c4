#include "cartpole_world.hpp"

#include <mutex>
#include <vector>

#include "bb/ode_runtime.hpp"

namespace bb {

CartPoleWorld::CartPoleWorld(const CartPoleParams& p) {
  ensure_ode_ready();
  world = dWorldCreate();
  threading = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(world, dThreadingImplementationGetFunctions(threading), threading);
  dWorldSetGravity(world, 0.0, 0.0, -p.g);

  cart = dBodyCreate(world);
  dMass cart_mass;
  // The slider removes every rotation of the cart; the inertia only has to
  // be positive definite.
  dMassSetBoxTotal(&cart_mass, p.M, 0.3, 0.2, 0.1);
  dBodySetMass(cart, &cart_mass);
  dBodySetPosition(cart, 0.0, 0.0, 0.0);

  pendulum = dBodyCreate(world);
  dMass pend_mass;
  // I about the hinge axis; the other axes are held by the hinge. ODE
  // needs them positive, so a zero I (point mass) gets a tiny value there.
  const double inertia = p.I > 0.0 ? p.I : 1e-12;
  dMassSetParameters(&pend_mass, p.m, 0.0, 0.0, 0.0, inertia, inertia, inertia, 0.0, 0.0, 0.0);
  dBodySetMass(pendulum, &pend_mass);
  dBodySetPosition(pendulum, 0.0, 0.0, p.l);

  slider = dJointCreateSlider(world, nullptr);
  dJointAttach(slider, cart, nullptr);
  dJointSetSliderAxis(slider, 1.0, 0.0, 0.0);

  // Created upright, so the hinge's zero is the upright pendulum.
  hinge = dJointCreateHinge(world, nullptr);
  dJointAttach(hinge, cart, pendulum);
  dJointSetHingeAnchor(hinge, 0.0, 0.0, 0.0);
  dJointSetHingeAxis(hinge, kCartPoleHingeAxis[0], kCartPoleHingeAxis[1], kCartPoleHingeAxis[2]);
}

CartPoleWorld::~CartPoleWorld() {
  if (world != nullptr) {
    dWorldSetStepThreadingImplementation(world, nullptr, nullptr);
    dWorldDestroy(world);  // destroys bodies and joints too
  }
  if (threading != nullptr) dThreadingFreeImplementation(threading);
}

namespace {
// Worlds whose step ODE abandoned with an error. Destroying one trips
// another of ODE's assertions (its step's job list was never emptied), so
// they are kept, never stepped nor freed: a few kilobytes per failed run,
// still reachable. (ODE's two 80-byte job records of the abandoned step
// are lost with its frames: the one true leak, once per failure.)
std::vector<CartPoleWorld*>& failed_worlds() {
  static auto* worlds = new std::vector<CartPoleWorld*>();
  return *worlds;
}
std::mutex failed_worlds_mutex;
}  // namespace

void keep_failed_world(std::unique_ptr<CartPoleWorld> world) {
  const std::lock_guard<std::mutex> lock(failed_worlds_mutex);
  failed_worlds().push_back(world.release());
}

}  // namespace bb
