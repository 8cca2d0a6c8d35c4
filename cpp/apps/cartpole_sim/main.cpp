// cartpole_sim: the ODE cart-pole with C++ controller blocks, no Python.
//
// Exit status: 0 the run completed; 1 a stop condition ended it (|phi| or
// |x| past its limit, or the state diverged); 2 bad arguments (the message
// names the flag); 3 the run failed (e.g. a non-finite or absurd force);
// 130 interrupted (Ctrl-C: the CSV holds the steps done).
#include <CLI/CLI.hpp>

#include <csignal>
#include <cmath>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "bb/errors.hpp"
#include "bb/interrupt.hpp"
#include "bb/transport/errors.hpp"
#include "sim_config.hpp"
#include "transport_flags.hpp"

namespace {

constexpr int kExitStopped = 1;
constexpr int kExitUsage = 2;
constexpr int kExitFailed = 3;
constexpr int kExitInterrupted = 130;  // 128 + SIGINT, as a shell reports it

// Ctrl-C ends the run after the current step, or at once when a transport
// waits on its peer; the engine stops, the CSV is written, exit 130.
extern "C" void on_sigint(int /*signal*/) { bb::request_interrupt(); }

// "T:NS" -> a tip impulse; throws CLI::ValidationError naming the flag.
bb::Disturbance parse_impulse(const std::string& flag, const std::string& text, bb::DisturbanceKind kind) {
  const auto colon = text.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no ':'");
    std::size_t used_t = 0, used_v = 0;
    const std::string t = text.substr(0, colon), v = text.substr(colon + 1);
    bb::Disturbance d;
    d.kind = kind;
    d.time = std::stod(t, &used_t);
    d.value = std::stod(v, &used_v);
    if (used_t != t.size() || used_v != v.size() || !(d.time >= 0.0) || !std::isfinite(d.value)) {
      throw std::invalid_argument("bad number");
    }
    return d;
  } catch (const std::exception&) {
    throw CLI::ValidationError(flag, "'" + text + "' is not TIME:IMPULSE (seconds >= 0 : N*s), e.g. 2:1");
  }
}

}  // namespace

int main(int argc, char** argv) {
  bb::app::SimConfig config;
  // Every plant default (substeps, limits, ...) is bb::CartPoleOptions'.
  bb::CartPoleOptions& plant = config.plant;
  plant.initial.phi = 0.1;

  CLI::App app{"cartpole_sim: the cart-pole on ODE with C++ controller blocks"};
  std::string controller = "pid";
  std::vector<std::string> impulses, cart_impulses;
  std::string csv_path;
  std::vector<double> k = config.k;

  app.add_option("--controller", controller, "none | pid (on phi) | lqr (state feedback)")
      ->check(CLI::IsMember({"none", "pid", "lqr"}))
      ->capture_default_str();
  app.add_option("--kp", config.kp, "PID proportional gain")->capture_default_str();
  app.add_option("--ki", config.ki, "PID integral gain")->capture_default_str();
  app.add_option("--kd", config.kd, "PID derivative gain")->capture_default_str();
  app.add_option("--pid-n", config.derivative_filter, "PID derivative filter coefficient, rad/s")
      ->capture_default_str();
  app.add_option("--k", k, "state-feedback gains K1,K2,K3,K4 on x,x_dot,phi,phi_dot (u = -K x)")
      ->delimiter(',')
      ->expected(4);
  app.add_option("--lpf-hz", config.lpf_hz, "low-pass cutoff on the actuator, Hz (0 = off)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--force-limit", plant.force_limit, "actuator force limit, N (inf = none)")
      ->capture_default_str();
  app.add_option("--M", plant.params.M, "cart mass, kg")->capture_default_str();
  app.add_option("--m", plant.params.m, "pendulum mass, kg")->capture_default_str();
  app.add_option("--b", plant.params.b, "cart friction, N s/m")->capture_default_str();
  app.add_option("--l", plant.params.l, "pivot to pendulum centre of mass, m")->capture_default_str();
  app.add_option("--I", plant.params.I, "pendulum inertia about its centre of mass, kg m^2")
      ->capture_default_str();
  app.add_option("--g", plant.params.g, "gravity, m/s^2")->capture_default_str();
  app.add_option("--phi0", plant.initial.phi, "initial phi, rad (0 upright, > 0 leans to -x)")
      ->capture_default_str();
  app.add_option("--x0", plant.initial.x, "initial cart position, m")->capture_default_str();
  app.add_option("--duration", config.duration, "simulated seconds")->capture_default_str();
  app.add_option("--dt", config.dt, "base step, s")->capture_default_str();
  app.add_option("--substeps", plant.substeps, "ODE steps per base step")->capture_default_str();
  app.add_option("--phi-limit", plant.phi_limit, "stop when |phi| exceeds, rad (inf = never)")
      ->capture_default_str();
  app.add_option("--track-limit", plant.track_limit, "stop when |x| exceeds, m (inf = never)")
      ->capture_default_str();
  app.add_option("--impulse", impulses, "pendulum-tip impulse TIME:NS along +x (repeatable)");
  app.add_option("--cart-impulse", cart_impulses, "cart impulse TIME:NS along +x (repeatable)");
  app.add_option("--phi-noise", plant.sensors[2].noise_std, "phi sensor noise std, rad")
      ->capture_default_str();
  app.add_option("--x-noise", plant.sensors[0].noise_std, "x sensor noise std, m")->capture_default_str();
  app.add_option("--seed", plant.seed, "sensor noise seed")->capture_default_str();
  app.add_option("--csv", csv_path, "write t,x,x_dot,phi,phi_dot,force per step to this file");
  bb::app::TransportFlags transport_flags;
  bb::app::add_transport_flags(app, transport_flags);

  try {
    app.parse(argc, argv);
    for (const std::string& s : impulses) {
      plant.disturbances.push_back(parse_impulse("--impulse", s, bb::DisturbanceKind::TipImpulse));
    }
    for (const std::string& s : cart_impulses) {
      plant.disturbances.push_back(parse_impulse("--cart-impulse", s, bb::DisturbanceKind::CartImpulse));
    }
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "cartpole_sim: " << e.what() << "\n";
    return kExitUsage;
  }
  config.k = k;
  config.controller = controller == "pid"   ? bb::app::ControllerKind::Pid
                      : controller == "lqr" ? bb::app::ControllerKind::Lqr
                                            : bb::app::ControllerKind::None;

  bb::app::SimSummary partial;
  std::ofstream csv_file;
  if (!csv_path.empty()) {
    csv_file.open(csv_path);
    if (!csv_file) {
      std::cerr << "cartpole_sim: --csv: cannot write '" << csv_path << "'\n";
      return kExitUsage;
    }
  }
  struct sigaction action {};
  action.sa_handler = on_sigint;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  try {
    config.external = bb::app::external_options(transport_flags);
    const bb::app::SimSummary summary =
        bb::app::run_simulation(config, csv_path.empty() ? nullptr : &csv_file, &partial);
    if (summary.result.kind == bb::StopKind::StopRequested) {
      std::cout << "stopped: " << summary.result.reason << "\n";
    }
    if (summary.transport) std::cout << bb::app::format_transport(summary) << "\n";
    std::cout << bb::app::format_summary(summary) << std::endl;
    if (summary.result.kind == bb::StopKind::Interrupted) {
      std::cerr << "cartpole_sim: interrupted after " << summary.result.steps << " steps\n";
      return kExitInterrupted;
    }
    return summary.result.kind == bb::StopKind::Completed ? 0 : kExitStopped;
  } catch (const bb::transport::BindError& e) {
    std::cerr << "cartpole_sim: --udp-local: " << e.what() << "\n";
    return kExitUsage;
  } catch (const bb::ParameterError& e) {
    std::cerr << "cartpole_sim: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    if (partial.transport) std::cout << bb::app::format_transport(partial) << std::endl;
    std::cerr << "cartpole_sim: run failed: " << e.what() << "\n";
    return kExitFailed;
  }
}
