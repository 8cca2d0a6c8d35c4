// ns/step of the plants beyond the cart-pole, each against the bare ODE
// world of its own URDF, in one run, medians of interleaved repeats:
//   rotary pendulum: (a) OdeMultibody on the generated QUBE-Servo 2 URDF,
//     the motor torque km (V - km theta_dot) / Rm computed inline every
//     sub-step, an LQR inline (the floor); (b) bb::RotaryPendulum::step
//     with the same LQR (the plant on it: input check and clamp, the motor,
//     the shell);
//   double pendulum on a cart (the shipped URDF, no C++ of its own):
//     (a) OdeMultibody free swing from near hanging (the floor); (b) a
//     MultibodyPlant of it, zero force through step().
// Final states are printed to show each pair did the same work.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "bb/block_api/denormals.hpp"
#include "bb/multibody/multibody_plant.hpp"
#include "bb/multibody/ode_multibody.hpp"
#include "bb/multibody/urdf_loader.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum.hpp"
#include "bb/presets/rotary_pendulum/rotary_pendulum_urdf.hpp"

namespace {
using Clock = std::chrono::steady_clock;
constexpr double kDt = 1e-3;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

template <class Run>
double ns_per_step(std::int64_t steps, Run&& run) {
  const auto t0 = Clock::now();
  run(steps);
  return std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(steps) * 1e9;
}

// An LQR of the QUBE-Servo 2 about upright (tests/python/test_rotary_pendulum.py's
// design), state theta, alpha, theta_dot, alpha_dot.
constexpr std::array<double, 4> kFurutaK = {-2.24, 45.38, -1.98, 3.41};
double furuta_lqr(const double* x) {
  return -(kFurutaK[0] * x[0] + kFurutaK[1] * x[1] + kFurutaK[2] * x[2] + kFurutaK[3] * x[3]);
}
}  // namespace

// bench_plants [STEPS]: STEPS per run (100000).
int main(int argc, char** argv) {
  const std::int64_t steps = argc > 1 ? std::atoll(argv[1]) : 100000;
  const int repeats = 5;
  // A balanced run decays towards subnormal numbers; flushed, as in a run.
  const bb::ScopedFlushDenormals flush;

  // Rotary pendulum.
  const bb::RotaryPendulumOptions furuta_options;
  const bb::RotaryPendulumParams& p = furuta_options.params;
  const int substeps = furuta_options.substeps;
  const std::array<double, 4> furuta_x0 = {0.0, 0.05, 0.0, 0.0};
  std::vector<double> fa, fb;
  double fa_alpha = 0.0, fb_alpha = 0.0;
  for (int r = 0; r < repeats; ++r) {
    {
      bb::OdeMultibody world(bb::load_urdf(bb::rotary_pendulum_urdf(p)), {0.0, 0.0, -p.g});
      const double q0[2] = {furuta_x0[0], furuta_x0[1]}, qd0[2] = {furuta_x0[2], furuta_x0[3]};
      world.set_state({q0, 2}, {qd0, 2});
      fa.push_back(ns_per_step(steps, [&](std::int64_t n) {
        double q[2], qd[2];
        for (std::int64_t i = 0; i < n; ++i) {
          world.get_state({q, 2}, {qd, 2});
          const double x[4] = {q[0], q[1], qd[0], qd[1]};
          const double v = std::clamp(furuta_lqr(x), -p.voltage_limit, p.voltage_limit);
          for (int s = 0; s < substeps; ++s) {
            const double effort[2] = {p.km * (v - p.km * world.joint_rate(0)) / p.Rm, 0.0};
            world.step(kDt / substeps, effort, nullptr, 0);
          }
        }
        world.get_state({q, 2}, {qd, 2});
        fa_alpha = q[1];
      }));
    }
    {
      bb::RotaryPendulumOptions o = furuta_options;
      o.initial = furuta_x0;
      bb::RotaryPendulum plant(o);
      fb.push_back(ns_per_step(steps, [&](std::int64_t n) {
        double x[4];
        for (std::int64_t i = 0; i < n; ++i) {
          plant.get_state({x, 4});
          const double v = std::clamp(furuta_lqr(x), -p.voltage_limit, p.voltage_limit);
          plant.step({&v, 1});
        }
        plant.get_state({x, 4});
        fb_alpha = x[1];
      }));
    }
  }
  std::printf("rotary pendulum (QUBE-Servo 2), %d sub-steps, LQR inline, %lld steps per run, median of %d\n",
              substeps, static_cast<long long>(steps), repeats);
  std::printf("  (a) bare ODE world of its URDF, motor inline %7.0f ns/step   1.00x (floor)\n", median(fa));
  std::printf("  (b) bb::RotaryPendulum::step                %7.0f ns/step   %.3fx\n", median(fb),
              median(fb) / median(fa));
  std::printf("  final alpha: (a) %.3g (b) %.3g rad\n", fa_alpha, fb_alpha);

  // Double pendulum on a cart, from its shipped URDF.
  const bb::MultibodyModel model = bb::load_urdf(BB_DOUBLE_PENDULUM_URDF);
  const double dq0[3] = {0.0, 3.0, 0.2}, dqd0[3] = {0.0, 0.0, 0.0};
  std::vector<double> da, db;
  double da_q1 = 0.0, db_q1 = 0.0;
  for (int r = 0; r < repeats; ++r) {
    {
      bb::OdeMultibody world(model);
      world.set_state({dq0, 3}, {dqd0, 3});
      da.push_back(ns_per_step(steps, [&](std::int64_t n) {
        const double effort[3] = {0.0, 0.0, 0.0};
        for (std::int64_t i = 0; i < n; ++i) world.step(kDt, effort, nullptr, 0);
        double q[3], qd[3];
        world.get_state({q, 3}, {qd, 3});
        da_q1 = q[1];
      }));
    }
    {
      bb::MultibodyPlantOptions o;
      o.q0 = {{"slider", dq0[0]}, {"hinge1", dq0[1]}, {"hinge2", dq0[2]}};
      bb::MultibodyPlant plant(model, o);
      double x[6];
      plant.get_state({x, 6});
      plant.set_state({x, 6});
      db.push_back(ns_per_step(steps, [&](std::int64_t n) {
        const double force = 0.0;
        for (std::int64_t i = 0; i < n; ++i) plant.step({&force, 1});
        plant.get_state({x, 6});
        db_q1 = x[1];
      }));
    }
  }
  std::printf("double pendulum on a cart (shipped URDF), 1 sub-step, free swing, %lld steps per run, median of %d\n",
              static_cast<long long>(steps), repeats);
  std::printf("  (a) bare ODE world of its URDF               %7.0f ns/step   1.00x (floor)\n", median(da));
  std::printf("  (b) MultibodyPlant::step                     %7.0f ns/step   %.3fx\n", median(db),
              median(db) / median(da));
  std::printf("  final hinge1.q: (a) %.6g (b) %.6g rad\n", da_q1, db_q1);
  return 0;
}
