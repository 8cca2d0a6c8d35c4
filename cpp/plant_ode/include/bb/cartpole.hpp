// The cart-pole plant as a block on ODE.
//
// Bodies: a cart on a slider joint along x, a pendulum on a hinge at the
// cart's centre; viscous friction -b x_dot on the cart. Ports, sensors,
// disturbances and limits: see CartPoleShell. Each plant owns its ODE world.
// An ODE internal error during a step (ode_runtime.cpp) ends the run with a
// PhysicsEngineError instead of aborting the process; the world is then
// rebuilt by set_state() (which every run's initialize calls).
#pragma once

#include <memory>
#include <string>

#include "bb/cartpole_shell.hpp"

namespace bb {

class CartPole : public CartPoleShell {
 public:
  explicit CartPole(CartPoleOptions opts = {}, std::string name = "plant");
  ~CartPole() override;

  void initialize(Context& ctx) override;

  CartPoleState state() const override;
  void set_state(const CartPoleState& s) override;
  // One plant step with a given cart force, outside any diagram (tests,
  // linearization, benchmarks): no sensors, disturbances or limits. A force
  // that is not finite or beyond max_force() is a ParameterError.
  void step(double force);
  // Kinetic + potential energy (potential zero at the pivot height).
  double energy() const;
  // Total x momentum of the cart and pendulum bodies, kg m/s.
  double momentum_x() const;

 protected:
  void advance(double cart_force, double tip_force) override;

 public:
  // The ODE objects of one plant (cartpole.cpp); public only so that
  // cartpole.cpp can keep the worlds that failed.
  struct World;

 private:
  // (Re)creates the ODE world, bodies and joints from options().
  void build_world();
  // Moves a world ODE failed in out of world_, never to be destroyed.
  void keep_failed_world();
  void apply_forces(double cart_force, double tip_force);

  std::unique_ptr<World> world_;
  bool world_failed_ = false;  // ODE raised an error mid-step: rebuild before stepping
  double phi_unwrapped_ = 0.0;  // continuous angle across +-pi
};

}  // namespace bb
