#include "bb/cartpole.hpp"

#include <ode/ode.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "bb/errors.hpp"
#include "bb/physics_engine_error.hpp"
#include "ode_runtime.hpp"

namespace bb {

namespace {

// The hinge axis is -y, so a positive rotation about it tilts the
// pendulum's +z axis towards -x: phi > 0 leans towards -x.
constexpr double kAxis[3] = {0.0, -1.0, 0.0};

// "what is allowed" for a ParameterError: `prefix` then `bound` in %g.
std::string within(const char* prefix, double bound, const char* unit) {
  char text[120];
  std::snprintf(text, sizeof text, "%s%g%s", prefix, bound, unit);
  return text;
}

double wrap_pi(double a) { return std::remainder(a, 2.0 * M_PI); }

}  // namespace

struct CartPole::World {
  dWorldID world = nullptr;
  // ODE's default step-threading object is shared by every world and is not
  // thread safe; each world gets its own so plants can step in parallel.
  dThreadingImplementationID threading = nullptr;
  dBodyID cart = nullptr;
  dBodyID pendulum = nullptr;
  dJointID slider = nullptr;
  dJointID hinge = nullptr;
  ~World() {
    if (world != nullptr) {
      dWorldSetStepThreadingImplementation(world, nullptr, nullptr);
      dWorldDestroy(world);  // destroys bodies and joints too
    }
    if (threading != nullptr) dThreadingFreeImplementation(threading);
  }
};

CartPole::CartPole(CartPoleOptions opts, std::string name) : CartPoleShell(std::move(opts), std::move(name)) {
  build_world();
  set_state(options().initial);
}

CartPole::~CartPole() {
  if (world_failed_) keep_failed_world();
}

namespace {
// Worlds whose step ODE abandoned with an error. Destroying one trips
// another of ODE's assertions (its step's job list was never emptied), so
// they are kept, never stepped nor freed: a few kilobytes per failed run,
// still reachable. (ODE's two 80-byte job records of the abandoned step
// are lost with its frames: the one true leak, once per failure.)
std::vector<CartPole::World*>& failed_worlds() {
  static auto* worlds = new std::vector<CartPole::World*>();
  return *worlds;
}
std::mutex failed_worlds_mutex;
}  // namespace

void CartPole::keep_failed_world() {
  const std::lock_guard<std::mutex> lock(failed_worlds_mutex);
  failed_worlds().push_back(world_.release());
  world_failed_ = false;
}

void CartPole::build_world() {
  ensure_ode_ready();
  if (world_failed_) keep_failed_world();
  world_ = std::make_unique<World>();
  const CartPoleParams& p = options().params;

  World& w = *world_;
  w.world = dWorldCreate();
  w.threading = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(w.world, dThreadingImplementationGetFunctions(w.threading), w.threading);
  dWorldSetGravity(w.world, 0.0, 0.0, -p.g);

  w.cart = dBodyCreate(w.world);
  dMass cart_mass;
  // The slider removes every rotation of the cart; the inertia only has to
  // be positive definite.
  dMassSetBoxTotal(&cart_mass, p.M, 0.3, 0.2, 0.1);
  dBodySetMass(w.cart, &cart_mass);
  dBodySetPosition(w.cart, 0.0, 0.0, 0.0);

  w.pendulum = dBodyCreate(w.world);
  dMass pend_mass;
  // I about the hinge axis; the other axes are held by the hinge. ODE
  // needs them positive, so a zero I (point mass) gets a tiny value there.
  const double inertia = p.I > 0.0 ? p.I : 1e-12;
  dMassSetParameters(&pend_mass, p.m, 0.0, 0.0, 0.0, inertia, inertia, inertia, 0.0, 0.0, 0.0);
  dBodySetMass(w.pendulum, &pend_mass);
  dBodySetPosition(w.pendulum, 0.0, 0.0, p.l);

  w.slider = dJointCreateSlider(w.world, nullptr);
  dJointAttach(w.slider, w.cart, nullptr);
  dJointSetSliderAxis(w.slider, 1.0, 0.0, 0.0);

  // Created upright, so the hinge's zero is the upright pendulum.
  w.hinge = dJointCreateHinge(w.world, nullptr);
  dJointAttach(w.hinge, w.cart, w.pendulum);
  dJointSetHingeAnchor(w.hinge, 0.0, 0.0, 0.0);
  dJointSetHingeAxis(w.hinge, kAxis[0], kAxis[1], kAxis[2]);
}

CartPoleState CartPole::state() const {
  const World& w = *world_;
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

void CartPole::set_state(const CartPoleState& s) {
  // ODE is never handed a state it cannot represent: NaN or huge values
  // trip its internal assertions (e.g. normalizing the rotation).
  const double values[] = {s.x, s.x_dot, s.phi, s.phi_dot};
  static const char* names[] = {"x", "x_dot", "phi", "phi_dot"};
  for (std::size_t i = 0; i < 4; ++i) {
    if (!(std::fabs(values[i]) <= options().divergence_bound)) {
      throw ParameterError(name(), std::string("state.") + names[i], values[i],
                           within("a finite value within +-divergence_bound = +-", options().divergence_bound, ""));
    }
  }
  // A world that failed mid-step is rebuilt (see advance()); the new state
  // replaces all of the old one anyway.
  if (world_failed_) build_world();
  ensure_ode_ready();
  const World& w = *world_;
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

void CartPole::apply_forces(double cart_force, double tip_force) {
  const World& w = *world_;
  const double x_dot = dBodyGetLinearVel(w.cart)[0];
  dBodyAddForce(w.cart, cart_force - options().params.b * x_dot, 0.0, 0.0);
  if (tip_force != 0.0) {
    // Tip = pivot + 2 l along the pendulum's own +z axis.
    const dReal* pivot = dBodyGetPosition(w.cart);
    const dReal* rot = dBodyGetRotation(w.pendulum);
    const double reach = 2.0 * options().params.l;
    dBodyAddForceAtPos(w.pendulum, tip_force, 0.0, 0.0, pivot[0] + reach * rot[2],
                       pivot[1] + reach * rot[6], pivot[2] + reach * rot[10]);
  }
}

void CartPole::step(double force) {
  if (!(std::fabs(force) <= max_force())) {
    throw ParameterError(name(), "force", force,
                         within("a finite force within +-max_force() = +-", max_force(), " N"));
  }
  advance(force, 0.0);
}

void CartPole::advance(double cart_force, double tip_force) {
  if (world_failed_) {
    throw PhysicsEngineError("plant '" + name() +
                             "': its ODE world failed in an earlier step; set_state() or a new run rebuilds it");
  }
  ensure_ode_ready();
  const World& w = *world_;
  const double h = options().dt / options().substeps;
  try {
    for (int i = 0; i < options().substeps; ++i) {
      apply_forces(cart_force, tip_force);
      dWorldStep(w.world, h);
    }
  } catch (const PhysicsEngineError& e) {
    // ODE's handlers throw from inside dWorldStep (ode_runtime.cpp): the
    // world is half-updated and its step memory in an unknown state, so it
    // never steps again; it is rebuilt before the next run.
    world_failed_ = true;
    char where[160];
    std::snprintf(where, sizeof where, "plant '%s': %s (at cart force %g N, tip force %g N)", name().c_str(), e.what(),
                  cart_force, tip_force);
    throw PhysicsEngineError(where);
  }
  // Unwrap: one step never turns the pendulum by pi.
  const dReal* rot = dBodyGetRotation(w.pendulum);
  const double raw = std::atan2(-rot[2], rot[10]);
  phi_unwrapped_ += wrap_pi(raw - phi_unwrapped_);
}

double CartPole::energy() const {
  const World& w = *world_;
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
  CartPoleShell::initialize(ctx);
}

}  // namespace bb
