// The Python binding of bb::Engine (blockbridge._core.Engine), shared by
// bind_engine.cpp and bind_batch.cpp (a batch steps many of them).
#pragma once

#include <memory>
#include <string>

#include "bb/block_api/engine.hpp"
#include "bb/block_api/log_sink.hpp"
#include "python_block.hpp"
#include "run_claim.hpp"

namespace bbpy {

// An Engine bound to the Python diagram object that it references.
struct PyEngine {
  PyEngine(const bb::Diagram& d, double dt, bool flush) : engine(d, bb::EngineOptions{dt, flush}), diagram(d) {
    for (const auto& b : d.blocks()) {
      if (dynamic_cast<const PythonBlock*>(b.get()) != nullptr) has_python_blocks = true;
    }
  }
  // The log's layout is fixed while this engine runs (other engines of the
  // same diagram may add channels: their runs are refused, not their logs).
  void require_idle(const char* what) const {
    if (running) throw SimulationBusy(std::string("cannot ") + what + " while this engine is running");
  }
  bb::Engine engine;
  const bb::Diagram& diagram;
  bool has_python_blocks = false;
  bool running = false;  // read and written with the GIL held
  std::unique_ptr<bb::LogSink> log_sink;  // set by stream_to
};


}  // namespace bbpy
