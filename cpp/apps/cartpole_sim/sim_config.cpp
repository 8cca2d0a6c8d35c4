#include "sim_config.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "bb/block_api/diagram.hpp"
#include "bb/blocks/low_pass.hpp"
#include "bb/blocks/pid.hpp"
#include "bb/blocks/sources.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/presets/cartpole/cartpole.hpp"
#include "bb/transport/external_controller.hpp"
#include "summary_sink.hpp"

namespace bb::app {

namespace {
// The controller block; its output port is "force".
Block& add_controller(Diagram& d, const SimConfig& c, const CartPole& plant) {
  if (c.external) {
    auto& ext = d.emplace<transport::ExternalController>(*c.external, "external");
    for (const std::string& s : c.external->sensors) d.connect(plant, s, ext, s);
    return ext;
  }
  switch (c.controller) {
    case ControllerKind::Pid: {
      blocks::PidOptions o;
      o.kp = c.kp;
      o.ki = c.ki;
      o.kd = c.kd;
      o.n = c.derivative_filter;
      o.u_min = -c.plant.force_limit;
      o.u_max = c.plant.force_limit;
      o.measurement_port = "phi";
      o.output_port = "force";
      auto& pid = d.emplace<blocks::Pid>(o, "pid");
      d.connect(plant, "phi", pid, "phi");
      return pid;
    }
    case ControllerKind::Lqr: {
      blocks::StateFeedbackOptions o;
      o.k = c.k;
      o.output_port = "force";
      auto& lqr = d.emplace<blocks::StateFeedback>(o, "lqr");
      for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) d.connect(plant, s, lqr, s);
      return lqr;
    }
    case ControllerKind::None:
      break;
  }
  // No controller: zero force. Constant's port is "y".
  return d.emplace<blocks::Constant>(std::vector<double>{0.0}, "no_controller");
}
}  // namespace

struct SimRun::Parts {
  SimConfig config;
  Diagram diagram;
  std::unique_ptr<Engine> engine;
  const transport::ExternalController* external = nullptr;
};

SimRun::SimRun(const SimConfig& config) : parts_(std::make_unique<Parts>()) {
  parts_->config = config;
  CartPoleOptions plant_options = config.plant;
  plant_options.dt = config.dt;

  Diagram& d = parts_->diagram;
  auto& plant = d.emplace<CartPole>(plant_options, "plant");
  Block& controller = add_controller(d, config, plant);
  const std::string ctrl_out = controller.output_ports()[0].name;
  if (config.lpf_hz > 0.0) {
    blocks::LowPassOptions o;
    o.cutoff_hz = config.lpf_hz;
    auto& lpf = d.emplace<blocks::LowPass>(o, "low_pass");
    d.connect(controller, ctrl_out, lpf, "u");
    d.connect(lpf, "y", plant, "force");
  } else {
    d.connect(controller, ctrl_out, plant, "force");
  }

  parts_->engine = std::make_unique<Engine>(d, EngineOptions{config.dt});
  Engine& engine = *parts_->engine;
  engine.steps_for(config.duration);  // checks the duration now, not when the run starts
  engine.set_log_every(config.log_every);
  for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) engine.log_output(plant, s, s);
  engine.log_probe(plant, "force_applied", "force");
  parts_->external = dynamic_cast<const transport::ExternalController*>(&controller);
}

SimRun::~SimRun() = default;

SimSummary SimRun::run(const std::string& csv_path, SimSummary* partial) {
  Engine& engine = *parts_->engine;
  const auto* external = parts_->external;
  std::unique_ptr<LogSink> csv;
  if (!csv_path.empty()) csv = std::make_unique<CsvFileSink>(csv_path);
  // The log streams through the summary into the CSV: never all in memory.
  SummarySink rows(csv.get());
  engine.set_log_sink(&rows);

  const auto start = std::chrono::steady_clock::now();
  const double realtime = parts_->config.realtime;
  PacingStats pacing;
  // A Ctrl-C during a pacing wait ends the run there, as Interrupted.
  std::optional<Pacer> pacer;
  if (realtime > 0.0) pacer.emplace("--realtime", realtime, engine.dt(), pacing);
  auto fill = [&](SimSummary& s) {
    s.realtime = realtime;
    s.pacing = pacing;
    s.final_phi = rows.summary().final_phi;
    s.max_abs_phi = rows.summary().max_abs_phi;
    s.max_abs_force = rows.summary().max_abs_force;
    s.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (external == nullptr) return;
    s.transport = external->counters();
    s.transport_peer = external->peer();
  };
  SimSummary summary;
  try {
    summary.result = engine.run(parts_->config.duration, pacer ? &*pacer : nullptr);
  } catch (...) {
    if (partial != nullptr) {
      partial->result = engine.last_result();
      fill(*partial);
    }
    throw;
  }
  fill(summary);
  return summary;
}

std::string format_summary(const SimSummary& s) {
  char line[320];
  std::snprintf(line, sizeof line,
                "summary: final_phi=%.6g rad max_abs_phi=%.6g rad max_abs_force=%.6g N steps=%lld "
                "wall_s=%.4f stop=%s",
                s.final_phi, s.max_abs_phi, s.max_abs_force, static_cast<long long>(s.result.steps),
                s.wall_seconds, to_string(s.result.kind));
  return line;
}

std::string format_pacing(const SimSummary& s) {
  if (!(s.realtime > 0.0)) return "";
  char line[200];
  std::snprintf(line, sizeof line, "realtime: factor=%g achieved=%.4g overruns=%lld worst_lateness_s=%.4g", s.realtime,
                s.pacing.achieved_factor(), static_cast<long long>(s.pacing.overruns), s.pacing.worst_lateness);
  return line;
}

std::string format_transport(const SimSummary& s) {
  if (!s.transport) return "";
  return "transport: " + s.transport_peer + ": " + s.transport->summary();
}

}  // namespace bb::app
