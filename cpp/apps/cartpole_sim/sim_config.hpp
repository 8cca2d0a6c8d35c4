// cartpole_sim's run: a configuration, the diagram it builds, and the summary.
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "bb/cartpole_params.hpp"
#include "bb/engine.hpp"
#include "bb/transport/counters.hpp"
#include "bb/transport/external_controller.hpp"

namespace bb::app {

enum class ControllerKind { None, Pid, Lqr };

struct SimConfig {
  ControllerKind controller = ControllerKind::Pid;
  // PID: the Control Tutorials' Kp and Kd with Ki = 20 (see README); LQR: the
  // tutorials' K (their sign convention is ours).
  double kp = 100.0;
  double ki = 20.0;  // the tutorials use 1; see README (tip impulses)
  double kd = 20.0;
  double derivative_filter = 100.0;  // N, rad/s
  std::vector<double> k = {-70.7107, -37.8345, 105.5298, 20.9238};
  double lpf_hz = 0.0;  // low-pass on the actuator; 0 = off
  // Set: the controller is an external process over UDP or shared memory
  // (bb::transport::ExternalController) instead of `controller`.
  std::optional<transport::ExternalControllerOptions> external;
  double duration = 10.0;
  double dt = CartPoleOptions{}.dt;
  CartPoleOptions plant;
};

struct SimSummary {
  RunResult result;
  double final_phi = 0.0;
  double max_abs_phi = 0.0;
  double max_abs_force = 0.0;
  double wall_seconds = 0.0;
  // With an external controller: its link and counters.
  std::optional<transport::TransportCounters> transport;
  std::string transport_peer;
};

// Builds plant -> controller -> [low-pass] -> plant, runs it, and writes the
// CSV (t,x,x_dot,phi,phi_dot,force; force = the force applied during the
// step that follows) to `csv` if given. Throws ParameterError for a bad
// configuration and BlockError when the run fails; then `partial`, if
// given, receives what is known (the transport counters).
SimSummary run_simulation(const SimConfig& config, std::ostream* csv, SimSummary* partial = nullptr);

// One line: final phi, max |phi|, max |force|, steps, wall seconds, stop.
std::string format_summary(const SimSummary& summary);
// One line, "transport: PEER: requests=... replies=... timeouts=...";
// empty without an external controller.
std::string format_transport(const SimSummary& summary);

}  // namespace bb::app
