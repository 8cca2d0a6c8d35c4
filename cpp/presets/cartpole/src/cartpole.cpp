#include "bb/presets/cartpole/cartpole.hpp"

#include <cstdio>
#include <string>

#include "bb/multibody/ode_multibody.hpp"
#include "bb/multibody/urdf_loader.hpp"
#include "bb/ode_runtime/ode_runtime.hpp"
#include "bb/ode_runtime/physics_engine_error.hpp"
#include "bb/presets/cartpole/cartpole_urdf.hpp"

namespace bb {

namespace {
// The generated URDF's moving joints, in its order (cartpole_urdf.hpp).
constexpr std::size_t kX = 0;
constexpr std::size_t kPhi = 1;
}  // namespace

CartPole::CartPole(CartPoleOptions opts, std::string name)
    : CartPolePlant(std::move(opts), std::move(name)),
      world_(std::make_unique<OdeMultibody>(load_urdf(cartpole_urdf(options())),
                                            std::array<double, 3>{0.0, 0.0, -options().params.g})) {
  set_state(options().initial);
}

CartPole::~CartPole() = default;

CartPoleState CartPole::state() const {
  double q[2], qd[2];
  world_->get_state({q, 2}, {qd, 2});
  return CartPoleState{q[kX], qd[kX], q[kPhi], qd[kPhi]};
}

void CartPole::assign_state(const CartPoleState& s) {
  // A world that failed mid-step is rebuilt by set_state (see advance()).
  const double q[2] = {s.x, s.phi};
  const double qd[2] = {s.x_dot, s.phi_dot};
  world_->set_state({q, 2}, {qd, 2});
}

void CartPole::advance(const double* u, const Load* loads, std::size_t load_count) {
  if (world_->failed()) {
    throw PhysicsEngineError("plant '" + name() +
                             "': its ODE world failed in an earlier step; set_state() or a new run rebuilds it");
  }
  const double h = options().dt / options().substeps;
  const double efforts[2] = {u[0], 0.0};  // the force on the cart; the pole is not driven
  try {
    for (int i = 0; i < options().substeps; ++i) world_->step(h, efforts, loads, load_count);
  } catch (const PhysicsEngineError& e) {
    // The world is half-updated: it never steps again and is rebuilt before the next run.
    char where[200];
    std::snprintf(where, sizeof where, "plant '%s': %s (at force %g N, with %zu disturbance load(s))",
                  name().c_str(), e.what(), u[0], load_count);
    throw PhysicsEngineError(where);
  }
}

double CartPole::energy() const { return world_->energy(); }

double CartPole::momentum_x() const { return world_->linear_momentum()[0]; }

void CartPole::initialize(Context& ctx) {
  ensure_ode_ready();  // this run may be on another thread than the constructor
  CartPolePlant::initialize(ctx);
}

}  // namespace bb
