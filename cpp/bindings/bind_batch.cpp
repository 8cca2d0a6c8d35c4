// Bindings of bb::Batch: blockbridge._core.BatchEngine and BatchSlot.
//
// A vectorized Python block is a PythonStage: the batch calls it on the
// calling thread, which takes the GIL for that call only; the copies step
// with the GIL released. A Python exception in the stage is kept as itself
// and re-raised by run_steps once every copy finished.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bb/block_api/batch.hpp"
#include "bb/block_api/batch_log_files.hpp"
#include "bb/block_api/interrupt.hpp"
#include "bind_engine.hpp"
#include "py_engine.hpp"
#include "python_block.hpp"
#include "run_guard.hpp"

namespace bbpy {

namespace {

// Thrown through bb::Batch in place of a Python exception (which needs the GIL).
class StageFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The vectorized block: `hook(phase, k, t)` with phase "initialize",
// "resume", "step" or "terminate" (blockbridge.batch calls the block's callbacks from it).
class PythonStage : public bb::VectorizedStage {
 public:
  explicit PythonStage(py::object hook) : hook_(std::move(hook)) {}
  ~PythonStage() override {
    py::gil_scoped_acquire gil;
    hook_ = py::object();
    pending_.reset();
  }
  void initialize() override { call("initialize", 0, 0.0); }
  void resume() override { call("resume", 0, 0.0); }
  void step(std::int64_t k, double t) override { call("step", k, t); }
  void terminate() override { call("terminate", 0, 0.0); }
  std::optional<py::error_already_set>& pending() { return pending_; }

 private:
  void call(const char* phase, std::int64_t k, double t) {
    py::gil_scoped_acquire gil;
    try {
      hook_(phase, k, t);
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();  // Ctrl-C stops the batch within a step
    } catch (py::error_already_set& e) {
      std::string what = e.what();
      if (!pending_) pending_.emplace(std::move(e));
      throw StageFailed(what.substr(0, what.find("\n\nAt:\n")));
    }
  }
  py::object hook_;
  std::optional<py::error_already_set> pending_;
};

struct PyBatch {
  PyBatch(const std::vector<PyEngine*>& engines, std::size_t threads, bool flush)
      : batch(plain(engines), threads, flush) {}
  static std::vector<bb::Engine*> plain(const std::vector<PyEngine*>& engines) {
    std::vector<bb::Engine*> out;
    for (PyEngine* e : engines) out.push_back(&e->engine);
    return out;
  }
  bb::Batch batch;
  std::vector<std::unique_ptr<PythonStage>> stages;
  std::vector<std::vector<std::size_t>> input_widths, output_widths;

  // Runs `fn` with the GIL released and Ctrl-C routed to the batch: the
  // first one ends it after the step in which it is seen (every copy and
  // stage terminated), then KeyboardInterrupt is raised when `steps` (the
  // call stepped); see ChainedSigint. A vectorized block's Python
  // exception comes out as itself.
  template <class Fn>
  void call(const Fn& fn, bool steps = false) {
    {
      const ChainedSigint chain;  // reads Python's handler: before the GIL goes
      try {
        py::gil_scoped_release release;
        fn();
      } catch (const StageFailed&) {
        for (auto& s : stages) {
          if (s->pending()) {
            py::error_already_set e = std::move(*s->pending());
            s->pending().reset();
            throw e;
          }
        }
        throw;
      }
    }
    if (steps && batch.interrupted()) {
      // Python's handler never saw the first Ctrl-C: raise its exception here.
      PyErr_SetNone(PyExc_KeyboardInterrupt);
      throw py::error_already_set();
    }
  }
};

// An (N, width) float64 view of a batch array that keeps the batch alive.
py::array_t<double> batch_view(py::object owner, double* data, std::size_t n, std::size_t width, bool writable) {
  const auto stride = static_cast<py::ssize_t>(sizeof(double));
  py::array_t<double> a({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(width)},
                        {stride * static_cast<py::ssize_t>(width), stride}, data, owner);
  if (!writable) py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

}  // namespace

void bind_batch(py::module_& m) {
  py::class_<bb::BatchSlot, bb::Block, std::shared_ptr<bb::BatchSlot>>(
      m, "BatchSlot", "The stand-in of a vectorized block inside one copy of a batch.")
      .def(py::init([](std::string name, const std::vector<PortSpec>& inputs, const std::vector<PortSpec>& outputs,
                       double period, double offset) {
             std::vector<bb::SlotPort> in, out;
             for (const PortSpec& p : inputs) in.push_back({p.name, p.width, p.direct_feedthrough});
             for (const PortSpec& p : outputs) out.push_back({p.name, p.width, true});
             return std::make_shared<bb::BatchSlot>(std::move(name), in, out, bb::SampleTime{period, offset});
           }),
           py::arg("name"), py::arg("inputs"), py::arg("outputs"), py::arg("period"), py::arg("offset"));

  py::class_<bb::BatchLogFiles>(m, "BatchLogFiles",
                                "A batch's log streamed to a folder: one (N, rows) .npy a signal, and t.npy.")
      .def(py::init<std::string, std::size_t, std::size_t>(), py::arg("folder"), py::arg("copies"),
           py::arg("chunk_bytes"))
      .def(
          "attach",
          [](bb::BatchLogFiles& f, const std::vector<PyEngine*>& engines) {
            for (std::size_t i = 0; i < engines.size(); ++i) {
              engines[i]->engine.set_log_sink(&f.sink(i), f.chunk_bytes());
            }
          },
          py::arg("engines"), "Sends copy i's log to its place in the files (keep this object alive meanwhile).")
      .def(
          "open",
          [](bb::BatchLogFiles& f, const PyEngine& first, const std::vector<double>& times) {
            f.open(first.engine.log().channels(), times);
          },
          py::arg("first"), py::arg("times"), "Creates the files for copy 0's log layout, rows at `times`.")
      .def("close", &bb::BatchLogFiles::close);

  py::class_<PyBatch>(m, "BatchEngine", "N engines stepped in lockstep (bb::Batch); see blockbridge.Batch.")
      .def(py::init([](const std::vector<PyEngine*>& engines, std::size_t threads, bool flush) {
             return std::make_unique<PyBatch>(engines, threads, flush);
           }),
           py::arg("engines"), py::arg("threads"), py::arg("flush_denormals") = true, py::keep_alive<1, 2>())
      .def_property_readonly("size", [](const PyBatch& b) { return b.batch.size(); })
      .def(
          "add_stage",
          [](PyBatch& b, const std::vector<std::shared_ptr<bb::BatchSlot>>& slots, py::object hook) {
            std::vector<bb::BatchSlot*> raw;
            for (const auto& s : slots) raw.push_back(s.get());
            b.stages.push_back(std::make_unique<PythonStage>(std::move(hook)));
            const std::size_t index = b.batch.add_stage(raw, b.stages.back().get());
            std::vector<std::size_t> in, out;
            for (const auto& p : slots.front()->input_ports()) in.push_back(p.width);
            for (const auto& p : slots.front()->output_ports()) out.push_back(p.width);
            b.input_widths.push_back(in);
            b.output_widths.push_back(out);
            return index;
          },
          py::arg("slots"), py::arg("hook"))
      .def(
          "input_array",
          [](py::object self, std::size_t stage, std::size_t port) {
            PyBatch& b = self.cast<PyBatch&>();
            return batch_view(self, b.batch.input_array(stage, port), b.batch.size(),
                              b.input_widths.at(stage).at(port), false);
          },
          py::arg("stage"), py::arg("port"), "The stage's input port as a read-only (N, width) view.")
      .def(
          "output_array",
          [](py::object self, std::size_t stage, std::size_t port) {
            PyBatch& b = self.cast<PyBatch&>();
            return batch_view(self, b.batch.output_array(stage, port), b.batch.size(),
                              b.output_widths.at(stage).at(port), true);
          },
          py::arg("stage"), py::arg("port"), "The stage's output port as a writable (N, width) view.")
      .def(
          "active",
          [](py::object self) {
            PyBatch& b = self.cast<PyBatch&>();
            py::array_t<bool> a({static_cast<py::ssize_t>(b.batch.size())}, {1},
                                reinterpret_cast<const bool*>(b.batch.active()), self);
            py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
            return a;
          },
          "Which copies are still running: a read-only (N,) bool view.")
      .def(
          "request_stop",
          [](PyBatch& b, std::size_t stage, const std::vector<std::size_t>& copies, const std::string& reason) {
            for (std::size_t i : copies) b.batch.request_stop(stage, i, reason);
          },
          py::arg("stage"), py::arg("copies"), py::arg("reason"))
      .def(
          "run_steps",
          [](PyBatch& b, std::int64_t steps, bool resume) {
            bb::clear_interrupt();  // a Ctrl-C meant for an earlier run does not end this one
            b.call([&] { b.batch.run_steps(steps, resume); }, true);
          },
          py::arg("steps"), py::arg("resume") = false,
          "Runs every copy; a vectorized block's exception is raised as itself; Ctrl-C ends every copy after "
          "its step (KeyboardInterrupt, the results kept). resume: every copy continues its last run.")
      .def(
          "start",
          [](PyBatch& b, std::int64_t max_steps) {
            bb::clear_interrupt();
            b.call([&] { b.batch.start(max_steps); });
          },
          py::arg("max_steps"), "Begins every copy (runs of at most max_steps steps); see advance().")
      .def(
          "advance", [](PyBatch& b, std::int64_t steps) { b.call([&] { b.batch.advance(steps); }, true); },
          py::arg("steps"), "Steps the active copies `steps` times (Ctrl-C: KeyboardInterrupt after a step).")
      .def(
          "restart", [](PyBatch& b, std::size_t copy) { b.call([&] { b.batch.restart(copy); }); }, py::arg("copy"),
          "Finishes copy `copy` and begins it again at its step 0.")
      .def(
          "observe", [](PyBatch& b) { b.call([&] { b.batch.observe(); }); },
          "Runs the next step up to the first vectorized block and holds there (its inputs gathered).")
      .def(
          "finish", [](PyBatch& b) { b.call([&] { b.batch.finish(); }); },
          "Ends the copies still running and terminates the vectorized blocks.")
      .def("results",
           [](const PyBatch& b) {
             py::list out;
             for (const bb::CopyResult& r : b.batch.results()) {
               py::dict d;
               d["kind"] = bb::to_string(r.run.kind);
               d["steps"] = r.run.steps;
               d["t_end"] = r.run.t_end;
               d["reason"] = r.run.reason;
               d["block"] = r.run.block;
               d["failed"] = static_cast<bool>(r.error);
               out.append(d);
             }
             return out;
           })
      .def(
          "raise_copy_error",
          [](const PyBatch& b, std::size_t copy) {
            const std::exception_ptr& e = b.batch.results().at(copy).error;
            if (e) std::rethrow_exception(e);
          },
          py::arg("copy"), "Raises copy `copy`'s error as a single run would (nothing when it had none).");
}

}  // namespace bbpy
