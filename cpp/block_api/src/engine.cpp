#include "bb/block_api/engine.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "bb/block_api/block_error.hpp"
#include "bb/block_api/denormals.hpp"
#include "bb/block_api/interrupt.hpp"
#include "bb/block_api/parameter_error.hpp"

namespace bb {

const char* to_string(StopKind kind) {
  switch (kind) {
    case StopKind::Completed:
      return "completed";
    case StopKind::StopRequested:
      return "stop condition";
    case StopKind::Interrupted:
      return "interrupted";
    case StopKind::Error:
      return "error";
  }
  return "unknown";
}

void Context::request_stop(const std::string& reason) { engine_->request_stop(block_index_, reason); }

std::shared_ptr<void> Context::buffer_owner() const { return engine_->buffer_owner(); }

Engine::Engine(const Diagram& diagram, EngineOptions options) : diagram_(diagram), options_(options) {
  require_positive("Engine", "dt", options_.dt);
  diagram_.check_connected();
  order_ = diagram_.execution_order();

  const auto& blocks = diagram_.blocks();
  std::size_t total = 0;
  for (const auto& b : blocks) {
    for (const OutputPort& p : b->output_ports()) total += p.width;
    total += b->initial_state().size();
  }
  storage_ = std::make_shared<std::vector<double>>(total, 0.0);
  double* next = storage_->data();

  slots_.resize(blocks.size());
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    Block& block = *blocks[b];
    BlockSlot& slot = slots_[b];
    slot.block = &block;
    slot.hits = resolve_sample_time(block.sample_time(), options_.dt, block.name());
    for (const OutputPort& p : block.output_ports()) {
      slot.out.emplace_back(next, p.width);
      next += p.width;
    }
    slot.in.resize(block.input_ports().size());
    slot.ctx.base_dt_ = options_.dt;
    slot.ctx.sample_period_ = static_cast<double>(slot.hits.period_steps) * options_.dt;
    slot.ctx.state_ = Span<double>(next, block.initial_state().size());
    next += block.initial_state().size();
    slot.ctx.parameters_ = &block.parameters();
    slot.ctx.engine_ = this;
    slot.ctx.block_index_ = b;
  }
  for (const Connection& c : diagram_.connections()) {
    Span<double> src = slots_[c.src_block].out[c.src_port];
    slots_[c.dst_block].in[c.dst_port] = Span<const double>(src.data(), src.size());
  }
}

void Engine::log_output(const Block& block, const std::string& port, std::string channel) {
  const std::size_t b = diagram_.index_of(block);
  const std::size_t p = block.output_index(port);
  if (channel.empty()) channel = block.name() + "." + port;
  const Span<double> s = slots_[b].out[p];
  log_.add_channel(std::move(channel), s.data(), s.size());
}

void Engine::log_input(const Block& block, const std::string& port, std::string channel) {
  const std::size_t b = diagram_.index_of(block);
  const std::size_t p = block.input_index(port);
  if (channel.empty()) channel = block.name() + "." + port;
  const Span<const double> s = slots_[b].in[p];
  log_.add_channel(std::move(channel), s.data(), s.size());
}

void Engine::log_probe(const Block& block, const std::string& probe, std::string channel) {
  diagram_.index_of(block);
  const Probe& p = block.probes()[block.probe_index(probe)];
  if (channel.empty()) channel = block.name() + "." + probe;
  log_.add_channel(std::move(channel), p.value.data(), p.value.size());
}

Span<const double> Engine::output_value(const Block& block, const std::string& port) const {
  const Span<double> s = slots_[diagram_.index_of(block)].out[block.output_index(port)];
  return {s.data(), s.size()};
}

void Engine::request_stop(std::size_t block_index, const std::string& reason) {
  if (stop_requested_) return;
  stop_requested_ = true;
  stop_block_ = block_index;
  stop_reason_ = reason;
}

void Engine::reset_for_run() {
  for (BlockSlot& slot : slots_) {
    for (const Span<double>& out : slot.out) std::fill(out.begin(), out.end(), 0.0);
    const std::vector<double>& initial = slot.block->initial_state();
    std::copy(initial.begin(), initial.end(), slot.ctx.state_.begin());
    slot.ctx.time_ = 0.0;
    slot.ctx.step_ = 0;
  }
}

void Engine::fail(const std::exception_ptr& error, const std::string& block, const char* callback, double time) {
  result_.kind = StopKind::Error;
  result_.block = block;
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    result_.reason = e.what();
  } catch (...) {
    result_.reason = "unknown exception";
  }
  // Rethrow inside a handler so the original is nested, type intact.
  try {
    std::rethrow_exception(error);
  } catch (...) {
    std::throw_with_nested(BlockError(block, callback, time, result_.reason));
  }
}

void Engine::terminate_initialized(std::size_t initialized) {
  const auto& blocks = diagram_.blocks();
  for (std::size_t i = initialized; i-- > 0;) {
    try {
      blocks[i]->terminate(slots_[i].ctx);
    } catch (...) {
      if (!terminate_error_) {
        terminate_error_ = std::current_exception();
        terminate_error_block_ = blocks[i]->name();
      }
    }
  }
}

std::int64_t Engine::steps_for(double duration) const {
  if (!(std::isfinite(duration) && duration >= 0.0)) {
    throw ParameterError("run", "duration", duration, "a finite value >= 0 (seconds)");
  }
  // Step k runs at t = k * dt, exact only while k is a whole double (< 2**53);
  // far past any run the log could hold, and far inside int64 (a longer
  // duration used to overflow it into a negative step count).
  constexpr double kMaxSteps = 9007199254740992.0;  // 2**53
  const double steps = std::round(duration / options_.dt) + 1.0;
  if (!(steps <= kMaxSteps)) {
    std::ostringstream expected;
    expected << "at most 2**53 steps: duration <= " << (kMaxSteps - 1.0) * options_.dt << " s at dt = " << options_.dt
             << " s";
    throw ParameterError("run", "duration", duration, expected.str());
  }
  return static_cast<std::int64_t>(steps);
}

RunResult Engine::run(double duration, StepMonitor* monitor, bool resume) {
  return run_steps(steps_for(duration) - (resume ? 1 : 0), monitor, resume);
}

Span<const double> Engine::input_value(const Block& block, const std::string& port) const {
  return slots_[diagram_.index_of(block)].in[block.input_index(port)];
}

RunResult Engine::run_steps(std::int64_t steps, StepMonitor* monitor, bool resume) {
  if (steps < 0) throw ParameterError("Engine::run_steps", "steps", static_cast<double>(steps), ">= 0");
  ScopedFlushDenormals flush(options_.flush_denormals);
  prepare(steps, resume);  // a log that cannot open is a LogWriteError of its own, before any block ran
  std::exception_ptr failure;
  try {
    initialize_all();
    for (std::int64_t k = first_step_; k <= last_step_; ++k) {
      outputs(k, 0, order_.size());
      updates(k);
      if (!end_step(k)) break;
      if (interrupt_requested() || (monitor != nullptr && monitor->after_step(k - first_step_, result_.t_end))) {
        result_.kind = StopKind::Interrupted;
        result_.reason = "interrupted";
        break;
      }
    }
  } catch (const RunInterrupted&) {
    // A block gave up waiting (e.g. on a transport peer): the step did not
    // complete, so the log ends at the previous one.
    result_.kind = StopKind::Interrupted;
    result_.reason = "interrupted";
  } catch (...) {
    failure = std::current_exception();
  }
  return finish(failure);
}

void Engine::begin(std::int64_t steps, bool resume) {
  if (steps < 0) throw ParameterError("Engine::begin", "steps", static_cast<double>(steps), ">= 0");
  prepare(steps, resume);
  initialize_all();
}

void Engine::prepare(std::int64_t steps, bool resume) {
  if (resume && !resumable_) {
    throw ParameterError("run", "resume",
                         "continues the last run, and there is none that completed (none ran, or it stopped early, "
                         "failed or was interrupted): run without resume first");
  }
  resumable_ = false;
  stop_requested_ = false;
  stop_reason_.clear();
  terminate_error_ = nullptr;
  terminate_error_block_.clear();
  result_ = RunResult{};
  if (resume) {
    first_step_ = last_step_ + 1;
    // A resumed run of no steps holds the update for the next one.
    held_update_ = steps > 0 ? last_step_ : -1;
    failed_time_ = static_cast<double>(last_step_) * options_.dt;
  } else {
    reset_for_run();
    first_step_ = 0;
    held_update_ = -1;
    failed_time_ = 0.0;
  }
  resuming_ = resume;
  initialized_ = 0;
  failed_callback_ = resume ? "resume" : "initialize";
  last_step_ = first_step_ + steps - 1;
  log_.reserve(static_cast<std::size_t>(steps), resume);
}

void Engine::initialize_all() {
  const auto& blocks = diagram_.blocks();
  for (; initialized_ < blocks.size(); ++initialized_) {
    failed_block_ = initialized_;
    if (resuming_) {
      blocks[initialized_]->resume(slots_[initialized_].ctx);
    } else {
      blocks[initialized_]->initialize(slots_[initialized_].ctx);
    }
  }
  if (held_update_ >= 0) {
    const std::int64_t k = held_update_;
    held_update_ = -1;
    updates(k);  // k < last_step_: a real update, the one the last run held
  }
}

void Engine::outputs(std::int64_t k, std::size_t from, std::size_t to) {
  const double t = static_cast<double>(k) * options_.dt;
  failed_time_ = t;
  failed_callback_ = "outputs";
  for (std::size_t i = from; i < to; ++i) {
    const std::size_t b = order_[i];
    BlockSlot& s = slots_[b];
    if (!s.hits.hit(k)) continue;
    failed_block_ = b;
    s.ctx.time_ = t;
    s.ctx.step_ = k;
    s.block->outputs(s.ctx, Inputs(s.in.data(), s.in.size()), Outputs(s.out.data(), s.out.size()));
  }
}

void Engine::updates(std::int64_t k) {
  // No step follows the run's last one, nor one a block asked to stop in
  // (its outputs()): nothing advances, so the state after the run is the
  // last row's.
  const bool last = k >= last_step_ || stop_requested_;
  failed_callback_ = last ? "last_step" : "update";
  for (std::size_t b : order_) {
    BlockSlot& s = slots_[b];
    if (!s.hits.hit(k)) continue;
    failed_block_ = b;
    const Inputs in(s.in.data(), s.in.size());
    if (last) {
      s.block->last_step(s.ctx, in);
    } else {
      s.block->update(s.ctx, in);
    }
  }
}

bool Engine::end_step(std::int64_t k) {
  const double t = static_cast<double>(k) * options_.dt;
  result_.steps = k - first_step_ + 1;
  result_.t_end = t;
  if (!log_.record(t)) {
    result_.kind = StopKind::Error;
    result_.reason = log_.write_error();
    return false;
  }
  if (stop_requested_) {
    result_.kind = StopKind::StopRequested;
    result_.reason = stop_reason_;
    result_.block = diagram_.blocks()[stop_block_]->name();
    return false;
  }
  return true;
}

RunResult Engine::finish(std::exception_ptr failure) {
  const auto& blocks = diagram_.blocks();
  terminate_initialized(initialized_);
  // The rows still buffered reach the sink however the run ended.
  const bool log_written = log_.finish();

  if (failure) fail(failure, blocks[failed_block_]->name(), failed_callback_, failed_time_);
  if (terminate_error_) fail(terminate_error_, terminate_error_block_, "terminate", result_.t_end);
  if (!log_written) {
    result_.kind = StopKind::Error;
    result_.reason = log_.write_error();
    throw LogWriteError(result_.reason);
  }
  // Only a run that reached its last step leaves a held update to resume from.
  resumable_ = result_.kind == StopKind::Completed && result_.steps == last_step_ - first_step_ + 1;
  return result_;
}

}  // namespace bb
