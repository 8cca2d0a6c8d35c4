#include "bb/cartpole_shell.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>

#include "bb/errors.hpp"

namespace bb {

namespace {
// Whole plant steps in `seconds`, rounded to nearest; INT64_MAX for inf.
std::int64_t to_step(double seconds, double dt) {
  if (!std::isfinite(seconds)) return INT64_MAX;
  return static_cast<std::int64_t>(std::llround(seconds / dt));
}

struct StateSignal {
  const char* name;
  const char* unit;
};
constexpr StateSignal kSignals[4] = {{"x", "m"}, {"x_dot", "m/s"}, {"phi", "rad"}, {"phi_dot", "rad/s"}};
}  // namespace

CartPoleShell::CartPoleShell(CartPoleOptions opts, std::string name)
    : Block(std::move(name)), options_(std::move(opts)) {
  options_.validate();
  max_force_ = options_.max_force();
  in_force_ = declare_input("force", 1, /*direct_feedthrough=*/false);
  declare_output("x", 1);
  declare_output("x_dot", 1);
  declare_output("phi", 1);
  declare_output("phi_dot", 1);
  force_probe_ = declare_probe("force_applied", 1);
  set_sample_time(SampleTime{options_.dt, 0.0});
}

void CartPoleShell::initialize(Context& ctx) {
  if (std::fabs(ctx.sample_period() - options_.dt) > 1e-12 * options_.dt) {
    throw DiagramError("plant '" + name() + "': its dt must be a whole multiple of the engine's base step");
  }
  set_state(options_.initial);
  step_ = 0;
  windows_.clear();
  for (const Disturbance& d : options_.disturbances) {
    const std::int64_t start = to_step(d.time, options_.dt);
    if (d.kind == DisturbanceKind::CartImpulse || d.kind == DisturbanceKind::TipImpulse) {
      windows_.push_back({d.kind, start, start + 1, d.value / options_.dt});
    } else {
      const std::int64_t len = to_step(d.duration, options_.dt);
      const std::int64_t end = len == INT64_MAX ? INT64_MAX : start + std::max<std::int64_t>(len, 1);
      windows_.push_back({d.kind, start, end, d.value});
    }
  }
  rng_.seed(options_.seed);
  normal_.reset();
  probe(force_probe_)[0] = 0.0;
  diverged_ = false;
}

double CartPoleShell::disturbance(DisturbanceKind impulse, DisturbanceKind force) const {
  double total = 0.0;
  for (const Window& w : windows_) {
    if ((w.kind == impulse || w.kind == force) && step_ >= w.start && step_ < w.end) total += w.force;
  }
  return total;
}

void CartPoleShell::outputs(Context& ctx, const Inputs& /*u*/, const Outputs& y) {
  const CartPoleState s = state();
  const double truth[4] = {s.x, s.x_dot, s.phi, s.phi_dot};
  for (std::size_t i = 0; i < 4; ++i) {
    double v = truth[i];
    const SensorModel& sensor = options_.sensors[i];
    if (sensor.noise_std > 0.0) v += sensor.noise_std * normal_(rng_);
    if (sensor.quantum > 0.0) v = sensor.quantum * std::round(v / sensor.quantum);
    y[i][0] = v;
  }
  char reason[160];
  // "Not within" rather than "beyond", so that NaN diverges too.
  for (std::size_t i = 0; i < 4; ++i) {
    if (!(std::fabs(truth[i]) <= options_.divergence_bound)) {
      std::snprintf(reason, sizeof reason, "diverged: |%s| = %.6g %s exceeds %.6g at t = %.6g s", kSignals[i].name,
                    std::fabs(truth[i]), kSignals[i].unit, options_.divergence_bound, ctx.time());
      ctx.request_stop(reason);
      diverged_ = true;  // nor is it stepped again: see update()
      return;
    }
  }
  if (std::fabs(s.phi) > options_.phi_limit) {
    std::snprintf(reason, sizeof reason, "phi limit: |phi| = %.6g rad > %.6g rad at t = %.6g s",
                  std::fabs(s.phi), options_.phi_limit, ctx.time());
    ctx.request_stop(reason);
  } else if (std::fabs(s.x) > options_.track_limit) {
    std::snprintf(reason, sizeof reason, "track limit: |x| = %.6g m > %.6g m at t = %.6g s",
                  std::fabs(s.x), options_.track_limit, ctx.time());
    ctx.request_stop(reason);
  }
}

void CartPoleShell::update(Context& ctx, const Inputs& u) {
  const double requested = u[in_force_][0];
  const double applied = std::clamp(requested, -options_.force_limit, options_.force_limit);
  // The run ends after this step; a diverged state is never integrated
  // further, so the physics never meets an overflow. The log's last row
  // still shows the force asked for.
  if (diverged_) {
    if (std::isfinite(applied)) probe(force_probe_)[0] = applied;
    return;
  }
  if (!std::isfinite(requested)) {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "plant '%s': input 'force' is %g at t = %.6g s; a non-finite force is never "
                  "applied to the physics",
                  name().c_str(), requested, ctx.time());
    throw NonFiniteSignalError(msg);
  }
  probe(force_probe_)[0] = applied;
  // A force the physics cannot take: a controller that has lost the
  // pendulum (its force grows with the state) or an absurd one. Like a
  // diverged state, it ends the run and is never applied.
  if (!(std::fabs(applied) <= max_force_)) {
    char reason[200];
    std::snprintf(reason, sizeof reason,
                  "diverged: |force| = %.6g N exceeds %.6g N at t = %.6g s (one step of it could throw the "
                  "state past divergence_bound)",
                  std::fabs(applied), max_force_, ctx.time());
    ctx.request_stop(reason);
    diverged_ = true;
    return;
  }
  advance(applied + disturbance(DisturbanceKind::CartImpulse, DisturbanceKind::CartForce),
          disturbance(DisturbanceKind::TipImpulse, DisturbanceKind::TipForce));
  ++step_;
}

}  // namespace bb
