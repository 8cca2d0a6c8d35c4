// Bindings of the block API: native blocks, Python blocks, diagram, engine.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <functional>
#include <memory>
#include <optional>

#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/block_api/log_sink.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bind_engine.hpp"
#include "bind_errors.hpp"
#include "port_ref.hpp"
#include "py_engine.hpp"
#include "python_block.hpp"
#include "run_claim.hpp"
#include "run_guard.hpp"
#include "live_link.hpp"
#include "py_types.hpp"

namespace bbpy {

namespace {
// The engine's log as a rows x columns float64 array that owns the log's
// storage (moved out of the engine, not copied): the result's signals are
// views of it, so a run's data is in memory once.
py::array_t<double> take_log_array(PyEngine& e) {
  const std::size_t rows = e.engine.log().rows();
  const std::size_t width = e.engine.log().row_width();
  auto* data = new std::vector<double>(e.engine.take_log_data());
  py::capsule owner(data, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  const auto stride = static_cast<py::ssize_t>(sizeof(double));
  return py::array_t<double>({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(width)},
                             {stride * static_cast<py::ssize_t>(width), stride}, data->data(), owner);
}

py::typing::Tuple<py::float_, py::float_> sample_time_tuple(const bb::SampleTime& st) {
  return py::typing::Tuple<py::float_, py::float_>(py::make_tuple(st.period, st.offset));
}

Record run_result_dict(const bb::RunResult& r) {
  Record d;
  d["kind"] = bb::to_string(r.kind);
  d["steps"] = r.steps;
  d["t_end"] = r.t_end;
  d["reason"] = r.reason;
  d["block"] = r.block;
  return d;
}
Record run(PyEngine& e, std::int64_t steps, double realtime, bool progress, LiveLink* live, bool resume = false) {
  bb::check_realtime_factor("run", realtime);
  bb::PacingStats pacing;
  bb::RunResult r;
  {
    const RunClaim claim(e.diagram);  // refuses a re-entrant or concurrent run before anything is touched
    e.running = true;
    struct ClearOnExit {
      bool& flag;
      ~ClearOnExit() { flag = false; }
    } clear_running{e.running};
    r = run_from_python(e.engine, steps, e.has_python_blocks, RunOptions{realtime, progress, live, resume}, pacing);
  }
  Record d = run_result_dict(r);
  const bb::PacingStats& paced = live != nullptr ? live->pacing() : pacing;
  d["overruns"] = paced.overruns;
  d["worst_lateness"] = paced.worst_lateness;
  if (paced.started) {
    py::dict p;
    p["achieved_factor"] = paced.achieved_factor();
    p["wake_lateness_p50"] = paced.wake_lateness_quantile(0.5);
    p["wake_lateness_p99"] = paced.wake_lateness_quantile(0.99);
    p["worst_wake_lateness"] = paced.worst_wake_lateness;
    d["pacing"] = p;
  }
  return d;
}

}  // namespace

void bind_engine(py::module_& m) {
  m.attr("REALTIME_MIN") = bb::kRealtimeMin;
  m.attr("REALTIME_MAX") = bb::kRealtimeMax;
  py::class_<PortRef>(m, "PortRef", "One port of one block: what connect() and log() take.")
      .def(py::init<py::object, std::string, bool>(), py::arg("block"), py::arg("port"), py::arg("is_output"))
      .def_readonly("block", &PortRef::block)
      .def_readonly("port", &PortRef::port)
      .def_readonly("is_output", &PortRef::is_output)
      .def("__repr__", [](const PortRef& p) {
        const std::string name = py::str(p.block.attr("name"));
        return std::string(p.is_output ? "<output " : "<input ") + name + "." + p.port + ">";
      });

  py::class_<bb::Block, std::shared_ptr<bb::Block>>(m, "NativeBlock", "A block implemented in C++.")
      .def_property("name", &bb::Block::name, &bb::Block::set_name)
      .def_property_readonly("inputs",
                             [](const bb::Block& b) {
                               py::typing::List<py::typing::Tuple<py::str, py::int_, py::bool_>> out;
                               for (const auto& p : b.input_ports()) out.append(py::make_tuple(p.name, p.width, p.direct_feedthrough));
                               return out;
                             })
      .def_property_readonly("outputs",
                             [](const bb::Block& b) {
                               py::typing::List<py::typing::Tuple<py::str, py::int_>> out;
                               for (const auto& p : b.output_ports()) out.append(py::make_tuple(p.name, p.width));
                               return out;
                             })
      .def_property_readonly("probes",
                             [](const bb::Block& b) {
                               py::typing::List<py::str> out;
                               for (const auto& p : b.probes()) out.append(p.name);
                               return out;
                             })
      .def_property_readonly("sample_time", [](const bb::Block& b) { return sample_time_tuple(b.sample_time()); })
      .def_property_readonly("tunable_parameters", &bb::Block::tunable_parameters,
                             "The parameters a viewer may change during a run (PID gains, a cutoff, ...).")
      .def("tunable_value", &bb::Block::tunable_value, py::arg("key"), "The current value of a tunable parameter.")
      .def("tune", &bb::Block::tune, py::arg("key"), py::arg("value"),
           "Sets a tunable parameter (kept for later runs); ParameterError if not tunable or refused.")
      .def(
          "input",
          [](py::object self, const std::string& port) {
            self.cast<const bb::Block&>().input_index(port);
            return PortRef{self, port, false};
          },
          py::arg("port"), "The input port `port` (DiagramError lists the ports if there is none).")
      .def(
          "output",
          [](py::object self, const std::string& port) {
            self.cast<const bb::Block&>().output_index(port);
            return PortRef{self, port, true};
          },
          py::arg("port"), "The output port `port` (DiagramError lists the ports if there is none).")
      .def("__repr__", [](const bb::Block& b) { return "<native block '" + b.name() + "'>"; });

  py::class_<PortSpec>(m, "PortSpec")
      .def(py::init<std::string, std::size_t, bool>(), py::arg("name"), py::arg("width"),
           py::arg("direct_feedthrough") = true);

  py::class_<PythonBlock, bb::Block, std::shared_ptr<PythonBlock>>(m, "PythonBlock",
                                                                    "The engine-side adapter of a Python bb.Block.")
      .def(py::init([](py::object impl, std::string name, std::vector<PortSpec> inputs, std::vector<PortSpec> outputs,
                       double period, double offset, std::vector<double> state, py::object port_map_type) {
             return std::make_shared<PythonBlock>(std::move(impl), std::move(name), inputs, outputs,
                                                  bb::SampleTime{period, offset}, std::move(state),
                                                  std::move(port_map_type));
           }),
           py::arg("impl"), py::arg("name"), py::arg("inputs"), py::arg("outputs"), py::arg("period"),
           py::arg("offset"), py::arg("state"), py::arg("port_map_type"))
      .def("set_parameter", &PythonBlock::set_parameter, py::arg("key"), py::arg("value"))
      .def_property_readonly("impl", &PythonBlock::impl);

  py::class_<PyContext>(m, "Context",
                        "What a Python block's callbacks see as `ctx`: valid inside the callbacks of the run "
                        "that passed it; kept past that run, any use raises ContextExpiredError.")
      .def_property_readonly("t", [](const PyContext& c) { return c.live().time(); }, "Simulation time, s.")
      .def_property_readonly("step", [](const PyContext& c) { return c.live().step(); }, "Major step index k.")
      .def_property_readonly("dt", [](const PyContext& c) { return c.live().base_dt(); }, "The base step, s.")
      .def_property_readonly("sample_period", [](const PyContext& c) { return c.live().sample_period(); },
                             "This block's period, s (the base step when inherited).")
      .def_property_readonly(
          "state",
          [](const PyContext& c) {
            c.live();
            return c.state;
          },
          "The block's discrete state (float64 view, reset each run).")
      .def_property_readonly(
          "params",
          [](const PyContext& c) {
            c.live();
            return c.params;
          },
          "The block's parameters: name -> float64 array.")
      .def(
          "request_stop", [](const PyContext& c, const std::string& reason) { c.live().request_stop(reason); },
          py::arg("reason"), "End the run after this step (a stop condition, not an error).");

  py::class_<bb::Diagram>(m, "Diagram", "Blocks and wires; see blockbridge.Simulation for the friendly API.")
      .def(py::init<>())
      .def(
          "add",
          [](bb::Diagram& d, std::shared_ptr<bb::Block> b) {
            RunClaim::require_idle(d, "add a block");
            d.add(std::move(b));
          },
          py::arg("block"))
      .def(
          "connect",
          [](bb::Diagram& d, const bb::Block& src, const std::string& output, const bb::Block& dst,
             const std::string& input) {
            RunClaim::require_idle(d, "connect blocks");
            d.connect(src, output, dst, input);
          },
          py::arg("src"), py::arg("output"), py::arg("dst"), py::arg("input"))
      .def("contains", &bb::Diagram::contains, py::arg("block"))
      .def("check_connected", &bb::Diagram::check_connected)
      .def(
          "connections",
          [](const bb::Diagram& d) {
            py::typing::List<py::typing::Tuple<py::str, py::str, py::str, py::str>> out;
            for (const bb::Connection& c : d.connections()) {
              const bb::Block& src = *d.blocks()[c.src_block];
              const bb::Block& dst = *d.blocks()[c.dst_block];
              out.append(py::make_tuple(src.name(), src.output_ports()[c.src_port].name, dst.name(),
                                        dst.input_ports()[c.dst_port].name));
            }
            return out;
          },
          "The wires as (source block, output, destination block, input) names, in the order they were made.")
      .def("execution_order", [](const bb::Diagram& d) {
        py::typing::List<py::str> names;
        for (std::size_t i : d.execution_order()) names.append(d.blocks()[i]->name());
        return names;
      });

  py::class_<PyEngine>(m, "Engine", "Runs a Diagram in lockstep at a fixed base step.")
      .def(py::init<const bb::Diagram&, double, bool>(), py::arg("diagram"), py::arg("dt"),
           py::arg("flush_denormals") = true, py::keep_alive<1, 2>())
      .def("log_output", [](PyEngine& e, const bb::Block& b, const std::string& port, const std::string& name) {
        e.require_idle("add a log channel");
        e.engine.log_output(b, port, name);
      }, py::arg("block"), py::arg("port"), py::arg("name"))
      .def("log_input", [](PyEngine& e, const bb::Block& b, const std::string& port, const std::string& name) {
        e.require_idle("add a log channel");
        e.engine.log_input(b, port, name);
      }, py::arg("block"), py::arg("port"), py::arg("name"))
      .def("log_probe", [](PyEngine& e, const bb::Block& b, const std::string& probe, const std::string& name) {
        e.require_idle("add a log channel");
        e.engine.log_probe(b, probe, name);
      }, py::arg("block"), py::arg("probe"), py::arg("name"))
      .def_property_readonly("has_python_blocks", [](const PyEngine& e) { return e.has_python_blocks; })
      .def(
          "run",
          // An optional reference (not a nullable pointer) so the signature says `LiveLink | None`.
          [](PyEngine& e, double duration, double realtime, bool progress,
             std::optional<std::reference_wrapper<LiveLink>> live, bool resume) {
            const std::int64_t steps = e.engine.steps_for(duration) - (resume ? 1 : 0);
            return run(e, steps, realtime, progress, live ? &live->get() : nullptr, resume);
          },
          py::arg("duration"), py::arg("realtime") = 0.0, py::arg("progress") = false, py::arg("live") = py::none(),
          py::arg("resume") = false,
          "Runs round(duration/dt) + 1 steps (t = 0 .. duration); resume: continues the last run, which must "
          "have completed, with round(duration/dt) steps after its last.")
      .def_property_readonly("can_resume", [](const PyEngine& e) { return e.engine.can_resume(); },
                             "Whether the last run completed, so that the next may resume it.")
      .def(
          "run_steps",
          [](PyEngine& e, std::int64_t steps, double realtime, bool progress) {
            return run(e, steps, realtime, progress, nullptr);
          },
          py::arg("steps"), py::arg("realtime") = 0.0, py::arg("progress") = false)
      .def("steps_for", [](const PyEngine& e, double duration) { return e.engine.steps_for(duration); },
           py::arg("duration"), "round(duration/dt) + 1: the major steps a run of `duration` makes.")
      .def("last_result", [](const PyEngine& e) { return run_result_dict(e.engine.last_result()); })
      .def(
          "check_log",
          [](const PyEngine& e, std::int64_t steps) {
            if (steps < 0) throw bb::ParameterError("check_log", "steps", static_cast<double>(steps), ">= 0");
            e.engine.log().check_fits(static_cast<std::size_t>(steps));
          },
          py::arg("steps"), "ParameterError if a run of `steps` could not keep its log (as run would, but before it).")
      .def("log_channels",
           [](const PyEngine& e) {
             py::typing::List<py::typing::Tuple<py::str, py::int_, py::int_>> out;
             for (const auto& c : e.engine.log().channels()) out.append(py::make_tuple(c.name, c.column + 1, c.width));
             return out;
           })
      .def("set_log_every", [](PyEngine& e, std::int64_t every) { e.engine.set_log_every(every); },
           py::arg("every"), "Log every `every`-th step (rows are steps 0, every, 2 every, ...).")
      .def(
          "stream_to",
          [](PyEngine& e, const std::optional<std::string>& path) {
            e.log_sink = path ? bb::make_file_sink(*path) : nullptr;
            e.engine.set_log_sink(e.log_sink.get());
          },
          py::arg("path"), "Write the log to `path` (.csv or .npy) in chunks during the run; None: in memory.")
      .def("log_array", &take_log_array,
           "The log as rows x columns, moved out of the engine (call once per run).");

  // A log that could not be written is an OSError naming the file and why.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const bb::LogWriteError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });
}

}  // namespace bbpy
