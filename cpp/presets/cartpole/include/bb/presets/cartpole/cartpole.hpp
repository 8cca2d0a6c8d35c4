// The cart-pole plant as a block on ODE.
//
// Its mechanism is a URDF generated from its parameters (cartpole_urdf():
// a cart on a prismatic joint "x" along x with viscous damping b, a pole on
// a continuous joint "phi" about -y at the cart's centre), simulated by the
// generic multibody world, as any URDF is. Ports, sensors, disturbances and
// limits: see CartPolePlant. Each plant owns its ODE world. An ODE internal
// error during a step (ode_runtime) ends the run with a PhysicsEngineError
// instead of aborting the process; the world is then rebuilt by set_state()
// (which every run's initialize calls).
#pragma once

#include <memory>
#include <string>

#include "bb/presets/cartpole/cartpole_plant.hpp"

namespace bb {

class OdeMultibody;

class CartPole : public CartPolePlant {
 public:
  explicit CartPole(CartPoleOptions opts = {}, std::string name = "plant");
  ~CartPole() override;

  void initialize(Context& ctx) override;

  CartPoleState state() const override;
  // Kinetic + potential energy (potential zero at the pivot height).
  double energy() const;
  // Total x momentum of the cart and pendulum bodies, kg m/s.
  double momentum_x() const;

 protected:
  void assign_state(const CartPoleState& s) override;
  void advance(const double* u, const Load* loads, std::size_t load_count) override;

 private:
  std::unique_ptr<OdeMultibody> world_;  // on cartpole_urdf(options())
};

}  // namespace bb
