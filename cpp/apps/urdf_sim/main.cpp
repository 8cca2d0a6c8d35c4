// urdf_sim: any mechanism from a URDF, on ODE, with C++ blocks only (the
// cart-pole's cartpole_sim, for any URDF).
//
//   urdf_sim arm.urdf --actuated shoulder --q0 shoulder=0.1 --duration 5 --csv log.csv
//   urdf_sim arm.urdf --gain 12,3 --csv log.csv        # u = -K x, state feedback
//   urdf_sim arm.urdf --realtime 1 --csv log.csv       # paced to the wall clock
//
// The actuated joints come from the URDF's <transmission> elements, or
// --actuated a,b. Open loop (no --gain) every effort is 0; --gain K is
// state feedback u = -K x (x: every joint's q in URDF order, then every qd;
// K row-major, one row per actuated joint). Exit status: 0 the run
// completed; 1 a stop condition ended it; 2 bad arguments or a URDF that
// cannot be simulated (the message names the flag, or the file, link or
// joint); 3 the run failed; 130 interrupted (SIGINT: the run ends after
// its step, or during a --realtime pacing wait). Whatever ran is in the CSV.
#include <CLI/CLI.hpp>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <map>
#include <optional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/block_api/interrupt.hpp"
#include "bb/block_api/log_sink.hpp"
#include "bb/block_api/pacer.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/multibody/multibody_plant.hpp"
#include "bb/multibody/urdf_error.hpp"
#include "bb/multibody/urdf_loader.hpp"
#include "realtime_flag.hpp"

namespace {

constexpr int kExitStopped = 1;
constexpr int kExitUsage = 2;
constexpr int kExitFailed = 3;
constexpr int kExitInterrupted = 128 + SIGINT;

// "a,b" -> {"a", "b"}.
std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string item;
  for (char c : text) {
    if (c == sep) {
      out.push_back(item);
      item.clear();
    } else {
      item += c;
    }
  }
  out.push_back(item);
  return out;
}

// "shoulder=0.1,elbow=-0.2" -> joint -> value; CLI::ValidationError naming the flag.
std::map<std::string, double> joint_values(const std::string& flag, const std::string& text) {
  std::map<std::string, double> out;
  if (text.empty()) return out;
  for (const std::string& pair : split(text, ',')) {
    const auto eq = pair.find('=');
    std::size_t used = 0;
    double value = 0.0;
    try {
      if (eq == std::string::npos || eq == 0) throw std::invalid_argument("no '='");
      value = std::stod(pair.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = std::string::npos;
    }
    if (used != pair.size() - eq - 1 || !std::isfinite(value)) {
      throw CLI::ValidationError(flag, "'" + pair + "' is not JOINT=VALUE (a finite number), e.g. shoulder=0.1");
    }
    out[pair.substr(0, eq)] = value;
  }
  return out;
}

std::string format(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"urdf_sim: any mechanism from a URDF on ODE, with C++ blocks"};
  std::string urdf, actuated, q0, qd0, csv_path;
  std::vector<double> gain;
  bool actuated_given = false;
  double duration = 5.0, dt = 1e-3, g = 9.81, realtime = 0.0;
  int substeps = 1;
  std::int64_t log_every = 1;
  app.add_option("urdf", urdf, "the URDF file")->required();
  app.add_option("--actuated", actuated, "actuated joints, a,b (default: the URDF's <transmission> joints)")
      ->each([&](const std::string&) { actuated_given = true; });
  app.add_option("--gain", gain, "state feedback u = -K x: K row-major, one row per actuated joint, one column "
                                 "per state value (every q, then every qd)")
      ->delimiter(',');
  app.add_option("--q0", q0, "initial joint positions, joint=value,... (m or rad)");
  app.add_option("--qd0", qd0, "initial joint rates, joint=value,... (m/s or rad/s)");
  app.add_option("--duration", duration, "simulated seconds")->capture_default_str();
  app.add_option("--dt", dt, "base step and plant period, s")->capture_default_str();
  app.add_option("--substeps", substeps, "ODE steps per plant period")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--g", g, "gravity along -z, m/s^2")->capture_default_str();
  app.add_option("--csv", csv_path, "write t and every logged signal per logged step to this file");
  app.add_option("--log-every", log_every, "log every n-th step only")->check(CLI::PositiveNumber)->capture_default_str();
  bb::app::add_realtime_flag(app, realtime);

  std::unique_ptr<bb::Diagram> diagram;
  bb::MultibodyPlant* plant = nullptr;
  std::unique_ptr<bb::Engine> engine;
  try {
    app.parse(argc, argv);
    bb::MultibodyPlantOptions o;
    o.shell.dt = dt;
    o.shell.substeps = substeps;
    o.gravity = {0.0, 0.0, -g};
    o.q0 = joint_values("--q0", q0);
    o.qd0 = joint_values("--qd0", qd0);
    if (actuated_given) {
      std::vector<bb::ActuatorSpec> specs;
      if (!actuated.empty()) {
        for (const std::string& joint : split(actuated, ',')) specs.push_back({joint, "", NAN, {}});
      }
      o.actuators = specs;
    }
    diagram = std::make_unique<bb::Diagram>();
    plant = &diagram->emplace<bb::MultibodyPlant>(bb::load_urdf(urdf), o, "plant");
    const std::size_t n = plant->state_size(), m = plant->input_size();
    std::vector<std::string> states;
    for (const bb::PlantSignal& s : plant->state_signals()) states.push_back(s.name);
    if (!gain.empty() && m == 0) {
      throw CLI::ValidationError("--gain", "the plant has no actuated joint (the URDF has no <transmission>; name "
                                           "them with --actuated)");
    }
    if (!gain.empty() && gain.size() != m * n) {
      throw CLI::ValidationError("--gain", std::to_string(gain.size()) + " values; expected " + std::to_string(m) +
                                               " x " + std::to_string(n) + " = " + std::to_string(m * n) +
                                               " (one row per actuated joint, one column per state value)");
    }
    // One state-feedback block per input (its row of K); open loop: all zero.
    for (std::size_t i = 0; i < m; ++i) {
      bb::blocks::StateFeedbackOptions so;
      so.state_ports = states;
      so.output_port = "u";
      so.k.assign(n, 0.0);
      if (!gain.empty()) so.k.assign(gain.begin() + static_cast<long>(i * n), gain.begin() + static_cast<long>((i + 1) * n));
      const std::string input = plant->input_signals()[i].name;
      auto& feedback = diagram->emplace<bb::blocks::StateFeedback>(so, "feedback_" + std::to_string(i));
      for (const std::string& s : states) diagram->connect(*plant, s, feedback, s);
      diagram->connect(feedback, "u", *plant, input);
    }
    engine = std::make_unique<bb::Engine>(*diagram, bb::EngineOptions{dt});
    for (const std::string& s : states) engine->log_output(*plant, s, s);
    for (const bb::PlantInput& in : plant->input_signals()) engine->log_probe(*plant, in.name + "_applied", in.name);
    engine->set_log_every(log_every);
    engine->steps_for(duration);  // checks the duration before anything runs
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "urdf_sim: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::invalid_argument& e) {  // UrdfError, ParameterError
    std::cerr << "urdf_sim: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::logic_error& e) {  // DiagramError
    std::cerr << "urdf_sim: " << e.what() << "\n";
    return kExitUsage;
  }

  std::unique_ptr<bb::CsvFileSink> sink;
  if (!csv_path.empty()) {
    sink = std::make_unique<bb::CsvFileSink>(csv_path);
    engine->set_log_sink(sink.get());
  }
  bb::PacingStats pacing;
  std::optional<bb::Pacer> pacer;
  if (realtime > 0.0) pacer.emplace("--realtime", realtime, dt, pacing);
  // Ctrl-C ends the run after its step (or its pacing wait), the CSV holding
  // every step up to there; a second one ends the process at once.
  bb::route_sigint_to_interrupt();
  try {
    const bb::RunResult r = engine->run(duration, pacer ? &*pacer : nullptr);
    std::vector<double> x(plant->state_size());
    plant->get_state({x.data(), x.size()});
    std::string state;
    for (std::size_t i = 0; i < x.size(); ++i) {
      state += (i ? ", " : "") + plant->state_signals()[i].name + " = " + format(x[i]);
    }
    std::cout << "urdf_sim: " << bb::to_string(r.kind) << " after " << r.steps << " steps (t = " << format(r.t_end)
              << " s)" << (r.reason.empty() ? "" : ": " + r.reason) << "\n  final state: " << state << std::endl;
    if (pacer) {
      std::cout << "  realtime: factor=" << format(realtime) << " achieved=" << format(pacing.achieved_factor())
                << " overruns=" << pacing.overruns << " worst_lateness_s=" << format(pacing.worst_lateness) << std::endl;
    }
    if (r.kind == bb::StopKind::Interrupted) {
      std::cerr << "urdf_sim: interrupted at t = " << format(r.t_end) << " s"
                << (csv_path.empty() ? "" : "; the CSV holds the steps up to there") << "\n";
      return kExitInterrupted;
    }
    return r.kind == bb::StopKind::Completed ? 0 : kExitStopped;
  } catch (const std::exception& e) {
    std::cerr << "urdf_sim: run failed: " << e.what() << "\n";
    return kExitFailed;
  }
}
