#include "bb/cartpole.hpp"

#include <ode/ode.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "bb/ode_runtime.hpp"
#include "bb/physics_engine_error.hpp"
#include "cartpole_world.hpp"

namespace bb {

namespace {
constexpr const double* kAxis = kCartPoleHingeAxis;

double wrap_pi(double a) { return std::remainder(a, 2.0 * M_PI); }
}  // namespace

CartPole::CartPole(CartPoleOptions opts, std::string name) : CartPolePlant(std::move(opts), std::move(name)) {
  build_world();
  set_state(options().initial);
}

CartPole::~CartPole() {
  if (world_failed_) keep_failed_world(std::move(world_));
}

void CartPole::build_world() {
  ensure_ode_ready();
  if (world_failed_) {
    keep_failed_world(std::move(world_));
    world_failed_ = false;
  }
  world_ = std::make_unique<CartPoleWorld>(options().params);
}

CartPoleState CartPole::state() const {
  const CartPoleWorld& w = *world_;
  const dReal* cart_pos = dBodyGetPosition(w.cart);
  const dReal* cart_vel = dBodyGetLinearVel(w.cart);
  const dReal* omega = dBodyGetAngularVel(w.pendulum);
  CartPoleState s;
  s.x = cart_pos[0];
  s.x_dot = cart_vel[0];
  s.phi = phi_unwrapped_;
  s.phi_dot = omega[0] * kAxis[0] + omega[1] * kAxis[1] + omega[2] * kAxis[2];
  return s;
}

void CartPole::assign_state(const CartPoleState& s) {
  // A world that failed mid-step is rebuilt (see advance()); the new state
  // replaces all of the old one anyway.
  if (world_failed_) build_world();
  ensure_ode_ready();
  const CartPoleWorld& w = *world_;
  const double l = options().params.l;
  const double sp = std::sin(s.phi);
  const double cp = std::cos(s.phi);

  dBodySetPosition(w.cart, s.x, 0.0, 0.0);
  dBodySetLinearVel(w.cart, s.x_dot, 0.0, 0.0);
  dBodySetAngularVel(w.cart, 0.0, 0.0, 0.0);
  dMatrix3 identity;
  dRSetIdentity(identity);
  dBodySetRotation(w.cart, identity);

  dMatrix3 r;
  dRFromAxisAndAngle(r, kAxis[0], kAxis[1], kAxis[2], s.phi);
  dBodySetRotation(w.pendulum, r);
  dBodySetPosition(w.pendulum, s.x - l * sp, 0.0, l * cp);
  // Centre-of-mass velocity: cart velocity + omega x r.
  dBodySetLinearVel(w.pendulum, s.x_dot - l * cp * s.phi_dot, 0.0, -l * sp * s.phi_dot);
  dBodySetAngularVel(w.pendulum, kAxis[0] * s.phi_dot, kAxis[1] * s.phi_dot, kAxis[2] * s.phi_dot);
  phi_unwrapped_ = s.phi;
}

void CartPole::apply_forces(double force, const Load* loads, std::size_t load_count) {
  const CartPoleWorld& w = *world_;
  // Every load on the cart acts as at its centre: the slider takes any
  // torque. Summed onto the actuator's force first, as one force.
  double cart[3] = {0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < load_count; ++i) {
    if (loads[i].link != kCartLink) continue;
    for (std::size_t c = 0; c < 3; ++c) cart[c] += loads[i].force[c];
  }
  const double x_dot = dBodyGetLinearVel(w.cart)[0];
  dBodyAddForce(w.cart, force + cart[0] - options().params.b * x_dot, cart[1], cart[2]);
  // A load on the pole at a point of its frame: origin at the pivot (the
  // cart's centre), axes the pendulum body's.
  const dReal* pivot = dBodyGetPosition(w.cart);
  const dReal* rot = dBodyGetRotation(w.pendulum);
  for (std::size_t i = 0; i < load_count; ++i) {
    const Load& load = loads[i];
    if (load.link != kPoleLink) continue;
    if (load.force[0] == 0.0 && load.force[1] == 0.0 && load.force[2] == 0.0) continue;
    const auto& p = load.point;
    dBodyAddForceAtPos(w.pendulum, load.force[0], load.force[1], load.force[2],
                       pivot[0] + (rot[0] * p[0] + rot[1] * p[1] + rot[2] * p[2]),
                       pivot[1] + (rot[4] * p[0] + rot[5] * p[1] + rot[6] * p[2]),
                       pivot[2] + (rot[8] * p[0] + rot[9] * p[1] + rot[10] * p[2]));
  }
}

void CartPole::advance(const double* u, const Load* loads, std::size_t load_count) {
  if (world_failed_) {
    throw PhysicsEngineError("plant '" + name() +
                             "': its ODE world failed in an earlier step; set_state() or a new run rebuilds it");
  }
  ensure_ode_ready();
  const CartPoleWorld& w = *world_;
  const double h = options().dt / options().substeps;
  try {
    for (int i = 0; i < options().substeps; ++i) {
      apply_forces(u[0], loads, load_count);
      dWorldStep(w.world, h);
    }
  } catch (const PhysicsEngineError& e) {
    // ODE's handlers throw from inside dWorldStep (ode_runtime.cpp): the
    // world is half-updated and its step memory in an unknown state, so it
    // never steps again; it is rebuilt before the next run.
    world_failed_ = true;
    char where[200];
    std::snprintf(where, sizeof where, "plant '%s': %s (at force %g N, with %zu disturbance load(s))",
                  name().c_str(), e.what(), u[0], load_count);
    throw PhysicsEngineError(where);
  }
  // Unwrap: one step never turns the pendulum by pi.
  const dReal* rot = dBodyGetRotation(w.pendulum);
  const double raw = std::atan2(-rot[2], rot[10]);
  phi_unwrapped_ += wrap_pi(raw - phi_unwrapped_);
}

double CartPole::energy() const {
  const CartPoleWorld& w = *world_;
  const CartPoleParams& p = options().params;
  const dReal* vc = dBodyGetLinearVel(w.cart);
  const dReal* vp = dBodyGetLinearVel(w.pendulum);
  const dReal* zp = dBodyGetPosition(w.pendulum);
  const CartPoleState s = state();
  const double kinetic = 0.5 * p.M * (vc[0] * vc[0] + vc[1] * vc[1] + vc[2] * vc[2]) +
                         0.5 * p.m * (vp[0] * vp[0] + vp[1] * vp[1] + vp[2] * vp[2]) +
                         0.5 * p.I * s.phi_dot * s.phi_dot;
  return kinetic + p.m * p.g * zp[2];
}

double CartPole::momentum_x() const {
  return options().params.M * dBodyGetLinearVel(world_->cart)[0] +
         options().params.m * dBodyGetLinearVel(world_->pendulum)[0];
}

void CartPole::initialize(Context& ctx) {
  ensure_ode_ready();  // this run may be on another thread than the constructor
  CartPolePlant::initialize(ctx);
}

}  // namespace bb
