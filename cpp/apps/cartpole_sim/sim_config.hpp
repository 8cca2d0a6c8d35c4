// cartpole_sim's run: a configuration, the diagram it builds, and the summary.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "bb/block_api/engine.hpp"
#include "bb/block_api/pacer.hpp"
#include "bb/presets/cartpole/cartpole_params.hpp"
#include "bb/transport/counters.hpp"
#include "bb/transport/external_controller.hpp"

namespace bb::app {

enum class ControllerKind { None, Pid, Lqr };

struct SimConfig {
  ControllerKind controller = ControllerKind::Pid;
  // PID: the Control Tutorials' Kp and Kd with Ki = 20 (see docs/guides/cartpole.md); LQR: the
  // tutorials' K (their sign convention is ours).
  double kp = 100.0;
  double ki = 20.0;  // the tutorials use 1; see docs/guides/cartpole.md (tip impulses)
  double kd = 20.0;
  double derivative_filter = 100.0;  // N, rad/s
  std::vector<double> k = {-70.7107, -37.8345, 105.5298, 20.9238};
  double lpf_hz = 0.0;  // low-pass on the actuator; 0 = off
  // Set: the controller is an external process over UDP or shared memory
  // (bb::transport::ExternalController) instead of `controller`.
  std::optional<transport::ExternalControllerOptions> external;
  double duration = 10.0;
  double dt = CartPoleOptions{}.dt;
  std::int64_t log_every = 1;  // log (and summarize) every n-th step
  // > 0: each step is held until the wall clock reaches its end time / realtime
  // (bb::Pacer); 0: as fast as it goes.
  double realtime = 0.0;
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
  // A paced run (config.realtime > 0): the factor asked for and what the pacer measured.
  double realtime = 0.0;
  PacingStats pacing;
};

// plant -> controller -> [low-pass] -> plant, built (and so every parameter
// checked: ParameterError, DiagramError) before anything runs or any file is
// touched.
class SimRun {
 public:
  explicit SimRun(const SimConfig& config);
  ~SimRun();
  SimRun(const SimRun&) = delete;
  SimRun& operator=(const SimRun&) = delete;

  // Runs, streaming the log as CSV (t,x,x_dot,phi,phi_dot,force; force = the
  // force applied during the step that follows) to `csv_path` unless it is
  // empty; the file is opened when the run starts and holds every logged row
  // however the run ends. A stop condition or an interrupt is a result.
  // Throws BlockError when the run fails and LogWriteError when the CSV
  // could not be written; then `partial`, if given, receives what is known
  // (the run so far, its summary figures, the transport counters).
  SimSummary run(const std::string& csv_path, SimSummary* partial = nullptr);

 private:
  struct Parts;
  std::unique_ptr<Parts> parts_;
};

// One line: final phi, max |phi|, max |force|, steps, wall seconds, stop.
std::string format_summary(const SimSummary& summary);
// One line, "transport: PEER: requests=... replies=... timeouts=...";
// empty without an external controller.
std::string format_transport(const SimSummary& summary);
// One line, "realtime: factor=... achieved=... overruns=... worst_lateness_s=...";
// empty for an unpaced run.
std::string format_pacing(const SimSummary& summary);

}  // namespace bb::app
