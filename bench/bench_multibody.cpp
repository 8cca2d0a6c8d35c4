// ns/step of the cart-pole three ways, in one run, medians of interleaved
// repeats: (a) the floor, a bare hand-written ODE cart-pole loop (two
// bodies, a slider and a hinge, nothing else); (b) the generic multibody
// world on the generated cart-pole URDF; (c) bb::CartPole's own step (the
// plant on it: input check, damping, unwrapping). Heap allocations per
// step of (b) and (c).
#include <ode/ode.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "alloc_counter.hpp"
#include "bb/block_api/denormals.hpp"
#include "bb/multibody/ode_multibody.hpp"
#include "bb/multibody/urdf_loader.hpp"
#include "bb/ode_runtime/ode_runtime.hpp"
#include "bb/presets/cartpole/cartpole.hpp"
#include "bb/presets/cartpole/cartpole_urdf.hpp"

namespace {
using Clock = std::chrono::steady_clock;

// An LQR for the default cart-pole (Control Tutorials), so that every loop
// runs the same balanced trajectory.
constexpr double kK[4] = {-70.7107, -37.8345, 105.5298, 20.9238};
constexpr double kDt = 1e-3;

double lqr(double x, double x_dot, double phi, double phi_dot) {
  return -(kK[0] * x + kK[1] * x_dot + kK[2] * phi + kK[3] * phi_dot);
}

// The cart-pole's options with these parameters, the rest the defaults.
bb::CartPoleOptions options_of(const bb::CartPoleParams& p) {
  bb::CartPoleOptions o;
  o.params = p;
  return o;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// (a) The cart-pole written by hand against ODE: the floor.
class BareCartPole {
 public:
  explicit BareCartPole(const bb::CartPoleParams& p) : p_(p) {
    bb::ensure_ode_ready();
    world_ = dWorldCreate();
    threading_ = dThreadingAllocateSelfThreadedImplementation();
    dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_), threading_);
    dWorldSetGravity(world_, 0.0, 0.0, -p.g);
    cart_ = dBodyCreate(world_);
    dMass mass;
    dMassSetBoxTotal(&mass, p.M, 0.3, 0.2, 0.1);
    dBodySetMass(cart_, &mass);
    pole_ = dBodyCreate(world_);
    dMassSetParameters(&mass, p.m, 0.0, 0.0, 0.0, p.I, p.I, p.I, 0.0, 0.0, 0.0);
    dBodySetMass(pole_, &mass);
    dBodySetPosition(pole_, 0.0, 0.0, p.l);
    slider_ = dJointCreateSlider(world_, nullptr);
    dJointAttach(slider_, cart_, nullptr);
    dJointSetSliderAxis(slider_, 1.0, 0.0, 0.0);
    hinge_ = dJointCreateHinge(world_, nullptr);
    dJointAttach(hinge_, pole_, cart_);
    dJointSetHingeAnchor(hinge_, 0.0, 0.0, 0.0);
    dJointSetHingeAxis(hinge_, 0.0, -1.0, 0.0);
    // phi0 = 0.1: the pole turned about -y by 0.1 rad around the pivot.
    dMatrix3 r;
    dRFromAxisAndAngle(r, 0.0, -1.0, 0.0, 0.1);
    dBodySetRotation(pole_, r);
    dBodySetPosition(pole_, -p.l * std::sin(0.1), 0.0, p.l * std::cos(0.1));
  }
  ~BareCartPole() {
    dWorldSetStepThreadingImplementation(world_, nullptr, nullptr);
    dWorldDestroy(world_);
    dThreadingFreeImplementation(threading_);
  }
  void step() {
    const double x_dot = dBodyGetLinearVel(cart_)[0];
    const double phi_dot = -dBodyGetAngularVel(pole_)[1];
    const double force = lqr(dBodyGetPosition(cart_)[0], x_dot, phi_, phi_dot);
    dBodyAddForce(cart_, force - p_.b * x_dot, 0.0, 0.0);
    dWorldStep(world_, kDt);
    const dReal* rot = dBodyGetRotation(pole_);
    phi_ += std::remainder(std::atan2(-rot[2], rot[10]) - phi_, 2.0 * M_PI);
  }
  double phi() const { return phi_; }

 private:
  bb::CartPoleParams p_;
  dWorldID world_;
  dThreadingImplementationID threading_;
  dBodyID cart_, pole_;
  dJointID slider_, hinge_;
  double phi_ = 0.1;
};

template <class Step>
double ns_per_step(std::int64_t steps, Step&& step) {
  bb::ScopedFlushDenormals flush;
  const auto t0 = Clock::now();
  for (std::int64_t k = 0; k < steps; ++k) step();
  return std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(steps) * 1e9;
}

template <class Step>
double allocations_per_step(Step&& step) {
  for (int k = 0; k < 100; ++k) step();
  const std::size_t a0 = bbbench::allocation_count();
  for (int k = 0; k < 10000; ++k) step();
  return static_cast<double>(bbbench::allocation_count() - a0) / 10000.0;
}
}  // namespace

// bench_multibody [STEPS [a|b|c]]: STEPS per run (300000); a letter runs
// that loop alone, once (for a profiler: valgrind --tool=callgrind).
int main(int argc, char** argv) {
  const std::int64_t steps = argc > 1 ? std::atoll(argv[1]) : 300000;
  const char only = argc > 2 ? argv[2][0] : '\0';
  const int repeats = only != '\0' ? 1 : 7;
  const bb::CartPoleParams params;
  std::vector<double> ta, tb, tc;
  double phi_a = 0.0, phi_b = 0.0, phi_c = 0.0;
  for (int r = 0; r < repeats; ++r) {  // interleaved, so drift in machine load hits all alike
    if (only == '\0' || only == 'a') {
      BareCartPole bare(params);
      ta.push_back(ns_per_step(steps, [&] { bare.step(); }));
      phi_a = bare.phi();
    }
    if (only == '\0' || only == 'b') {
      bb::OdeMultibody world(bb::load_urdf(bb::cartpole_urdf(options_of(params))), {0.0, 0.0, -params.g});
      const double q0[2] = {0.0, 0.1}, qd0[2] = {0.0, 0.0};
      world.set_state({q0, 2}, {qd0, 2});
      double q[2], qd[2], effort[2] = {0.0, 0.0};
      world.get_state({q, 2}, {qd, 2});
      tb.push_back(ns_per_step(steps, [&] {
        effort[0] = lqr(q[0], qd[0], q[1], qd[1]);
        world.step(kDt, effort, nullptr, 0);
        world.get_state({q, 2}, {qd, 2});
      }));
      phi_b = q[1];
    }
    if (only == '\0' || only == 'c') {
      bb::CartPoleOptions o;
      o.initial.phi = 0.1;
      o.substeps = 1;
      bb::CartPole plant(o);
      tc.push_back(ns_per_step(steps, [&] {
        const bb::CartPoleState s = plant.state();
        plant.step(lqr(s.x, s.x_dot, s.phi, s.phi_dot));
      }));
      phi_c = plant.state().phi;
    }
  }
  if (only != '\0') return 0;
  const double a = median(ta);
  std::printf("cart-pole step, %lld steps per run, median of %d interleaved runs (dt = 1 ms, LQR inline)\n",
              static_cast<long long>(steps), repeats);
  std::printf("  (a) bare hand-written ODE loop        %7.0f ns/step   1.00x (floor)\n", a);
  std::printf("  (b) OdeMultibody on the cart-pole URDF %6.0f ns/step   %.3fx\n", median(tb), median(tb) / a);
  std::printf("  (c) bb::CartPole::step                %7.0f ns/step   %.3fx\n", median(tc), median(tc) / a);
  std::printf("  final phi: (a) %.3g (b) %.3g (c) %.3g rad\n", phi_a, phi_b, phi_c);

  bb::OdeMultibody world(bb::load_urdf(bb::cartpole_urdf(options_of(params))), {0.0, 0.0, -params.g});
  const double effort[2] = {0.1, 0.0};
  bb::CartPole plant;
  std::printf("heap allocations per step: (b) %.4f  (c) %.4f\n",
              allocations_per_step([&] { world.step(kDt, effort, nullptr, 0); }),
              allocations_per_step([&] { plant.step(0.1); }));
  return 0;
}
