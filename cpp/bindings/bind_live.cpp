// blockbridge._core.LiveLink: the engine side of the browser viewer
// (blockbridge.view); see live_link.hpp.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>

#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bind_engine.hpp"
#include "live_link.hpp"
#include "py_engine.hpp"

namespace bbpy {

namespace py = pybind11;

namespace {
using Change = std::tuple<std::int64_t, std::string, std::shared_ptr<bb::Block>, std::string, double,
                          std::array<double, 3>>;

// A watched signal: an output port of `block`, else one of its probes.
LiveSource source_of(const PyEngine& e, const bb::Block& block, const std::string& name) {
  for (const auto& port : block.output_ports()) {
    if (port.name == name) {
      const bb::Span<const double> s = e.engine.output_value(block, name);
      return {s.data(), s.size()};
    }
  }
  const auto& probe = block.probes()[block.probe_index(name)];  // DiagramError listing the probes if none
  return {probe.value.data(), probe.value.size()};
}

void require_tunable(const bb::Block& block, const std::string& key) {
  const auto keys = block.tunable_parameters();
  if (std::find(keys.begin(), keys.end(), key) == keys.end()) block.tunable_value(key);  // throws, listing them
}

LiveChange tune_change(std::shared_ptr<bb::Block> block, const std::string& key, double value) {
  require_tunable(*block, key);
  LiveChange c;
  c.kind = LiveChange::Kind::Tune;
  c.block = std::move(block);
  c.key = key;
  c.value = value;
  return c;
}

LiveChange kick_change(std::shared_ptr<bb::Block> block, const std::string& at, double value,
                       const std::array<double, 3>& direction) {
  auto plant = std::dynamic_pointer_cast<bb::PlantShell>(block);
  if (!plant) throw bb::ParameterError("block '" + block->name() + "'", "kick", "only a plant can be kicked");
  plant->resolve_place(at);  // ParameterError naming the places there are, now rather than mid-run
  LiveChange c;
  c.kind = LiveChange::Kind::Kick;
  c.block = std::move(block);
  c.key = at;
  c.value = value;
  c.direction = direction;
  return c;
}
}  // namespace

void declare_live(py::module_& m) {
  py::class_<LiveLink>(m, "LiveLink",
                       "The engine side of a viewer: publishes watched signals every publish_every steps into a "
                       "ring, applies queued or scheduled changes at step boundaries, paces, pauses, resets.");
}

void bind_live(py::module_& m) {
  py::reinterpret_borrow<py::class_<LiveLink>>(m.attr("LiveLink"))
      .def(py::init([](const PyEngine& e, const std::vector<std::pair<std::shared_ptr<bb::Block>, std::string>>& sources,
                       std::int64_t publish_every, std::size_t capacity) {
             std::vector<LiveSource> resolved;
             for (const auto& [block, name] : sources) resolved.push_back(source_of(e, *block, name));
             return std::make_unique<LiveLink>(std::move(resolved), publish_every, capacity, e.engine.dt());
           }),
           py::arg("engine"), py::arg("sources"), py::arg("publish_every"), py::arg("capacity") = 4096,
           py::keep_alive<1, 2>())
      .def_property_readonly("row_width", &LiveLink::row_width, "1 (t) + the watched signals' widths.")
      .def(
          "read",
          [](LiveLink& link) {
            std::vector<double> rows;
            std::size_t n = 0;
            {
              const py::gil_scoped_release release;
              n = link.read(rows);
            }
            py::array_t<double> out({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(link.row_width())});
            std::copy(rows.begin(), rows.end(), out.mutable_data());
            return out;
          },
          "The rows (t, signals...) published since the last read.")
      .def(
          "queue_tune",
          [](LiveLink& link, std::shared_ptr<bb::Block> block, const std::string& key, double value) {
            link.queue(tune_change(std::move(block), key, value));
          },
          py::arg("block"), py::arg("key"), py::arg("value"), "Sets a tunable parameter at the next step boundary.")
      .def(
          "queue_tunes",
          [](LiveLink& link, const std::vector<std::tuple<std::shared_ptr<bb::Block>, std::string, double>>& tunes) {
            std::vector<LiveChange> changes;
            for (const auto& [block, key, value] : tunes) changes.push_back(tune_change(block, key, value));
            link.queue(std::move(changes));
          },
          py::arg("tunes"), "(block, key, value) set together, at the same step boundary.")
      .def(
          "queue_kick",
          [](LiveLink& link, std::shared_ptr<bb::Block> block, const std::string& at, double value,
             const std::array<double, 3>& direction) { link.queue(kick_change(std::move(block), at, value, direction)); },
          py::arg("plant"), py::arg("at"), py::arg("value"), py::arg("direction"),
          "An impulse (N s) at a place of the plant over the next step.")
      .def(
          "schedule",
          [](LiveLink& link, const std::vector<Change>& changes) {
            std::vector<LiveChange> out;
            for (const auto& [step, kind, block, key, value, direction] : changes) {
              if (kind != "tune" && kind != "kick") {
                throw bb::ParameterError("schedule", "kind", "is '" + kind + "': expected 'tune' or 'kick'");
              }
              LiveChange c = kind == "tune" ? tune_change(block, key, value) : kick_change(block, key, value, direction);
              c.step = step;
              out.push_back(std::move(c));
            }
            link.schedule(std::move(out));
          },
          py::arg("changes"), "(step, 'tune'|'kick', block, key, value, direction) to apply in the next run.")
      .def("applied",
           [](const LiveLink& link) {
             py::list out;
             for (const LiveChange& c : link.applied()) {
               out.append(py::make_tuple(c.step, c.kind == LiveChange::Kind::Tune ? "tune" : "kick", c.block,
                                         c.key, c.value, c.direction));
             }
             return out;
           },
           "The changes this run applied: (step from which it holds, kind, block, key, value, direction).")
      .def("take_errors", &LiveLink::take_errors, "Messages of changes a block refused, since the last call.")
      .def_property("realtime", &LiveLink::realtime, &LiveLink::set_realtime,
                    "Pacing factor (1 = real time, 0 = as fast as possible); may change during the run.")
      .def_property("paused", &LiveLink::paused, &LiveLink::set_paused)
      .def("request_reset", &LiveLink::request_reset, "Ends the run after this step as 'reset from the viewer'.")
      .def("request_stop", &LiveLink::request_stop, "Ends the run after this step as 'stopped from the viewer'.");
}

}  // namespace bbpy
