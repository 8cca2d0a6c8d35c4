#include "bb/block_api/batch.hpp"

#include <algorithm>
#include <chrono>
#include <utility>

#include "bb/block_api/batch_shares.hpp"
#include "batch_team.hpp"
#include "bb/block_api/denormals.hpp"
#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/interrupt.hpp"
#include "bb/block_api/parameter_error.hpp"

namespace bb {

Batch::Batch(std::vector<Engine*> copies, std::size_t threads, bool flush_denormals)
    : copies_(std::move(copies)), threads_(threads), flush_denormals_(flush_denormals) {
  if (copies_.empty()) throw ParameterError("Batch", "n", 0.0, "at least one copy");
  if (threads_ < 1) throw ParameterError("Batch", "threads", static_cast<double>(threads_), "an integer >= 1");
  threads_ = std::min(threads_, copies_.size());
  const Engine& first = *copies_.front();
  for (std::size_t i = 1; i < copies_.size(); ++i) {
    if (copies_[i]->dt() != first.dt() || copies_[i]->execution_order().size() != first.execution_order().size()) {
      throw DiagramError("Batch: copy " + std::to_string(i) +
                         " is not the same diagram as copy 0 (its step or its blocks differ)");
    }
  }
  active_.assign(copies_.size(), 0);
  team_ = std::make_unique<Team>(threads_, flush_denormals_);
  shares_ = std::make_unique<BatchShares>(copies_.size(), threads_);
}

Batch::~Batch() = default;

namespace {
// The position of `block` in the engine's execution order.
std::size_t position_of(const Engine& e, const Block& block) {
  const auto& order = e.execution_order();
  for (std::size_t p = 0; p < order.size(); ++p) {
    if (e.diagram().blocks()[order[p]].get() == &block) return p;
  }
  throw DiagramError("Batch: vectorized block '" + block.name() + "' is not in its copy's diagram");
}
}  // namespace

std::size_t Batch::add_stage(std::vector<BatchSlot*> slots, VectorizedStage* stage) {
  const std::size_t n = copies_.size();
  if (slots.size() != n || stage == nullptr) throw DiagramError("Batch: a vectorized block needs one slot per copy");
  Stage s;
  s.impl = stage;
  s.slots = std::move(slots);
  const BatchSlot& first = *s.slots.front();
  s.hits = resolve_sample_time(first.sample_time(), copies_.front()->dt(), first.name());
  s.position = position_of(*copies_.front(), first);
  for (const Stage& other : stages_) {
    if (other.position == s.position) throw DiagramError("Batch: vectorized block '" + first.name() + "' added twice");
  }
  for (const InputPort& p : first.input_ports()) s.inputs.emplace_back(n * p.width, 0.0);
  for (const OutputPort& p : first.output_ports()) s.outputs.emplace_back(n * p.width, 0.0);
  s.feeds.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    BatchSlot& slot = *s.slots[i];
    if (position_of(*copies_[i], slot) != s.position) {
      throw DiagramError("Batch: vectorized block '" + first.name() + "' sits elsewhere in copy " +
                         std::to_string(i) + "'s execution order than in copy 0's");
    }
    std::vector<const double*> rows;
    for (std::size_t p = 0; p < first.output_ports().size(); ++p) {
      rows.push_back(s.outputs[p].data() + i * first.output_ports()[p].width);
    }
    slot.bind(i, std::move(rows));
    for (const InputPort& p : first.input_ports()) s.feeds[i].push_back(copies_[i]->input_value(slot, p.name));
  }
  stages_.push_back(std::move(s));
  // Stages run in execution order; their indices are the order of adding.
  return stages_.size() - 1;
}

double* Batch::input_array(std::size_t stage, std::size_t port) { return stages_.at(stage).inputs.at(port).data(); }
double* Batch::output_array(std::size_t stage, std::size_t port) { return stages_.at(stage).outputs.at(port).data(); }

void Batch::request_stop(std::size_t stage, std::size_t copy, std::string reason) {
  stages_.at(stage).slots.at(copy)->request_stop(std::move(reason));
}

template <class Fn>
void Batch::for_active(const Fn& fn) {
  BatchShares& shares = *shares_;
  team_->run([&](std::size_t w) {
    const auto started = std::chrono::steady_clock::now();
    for (std::size_t i = shares.begin(w); i < shares.end(w); ++i) {
      if (active_[i] == 0) continue;
      try {
        fn(i);
      } catch (...) {
        finish_copy(i, std::current_exception());
      }
    }
    shares.record(w, std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  });
  shares.after_job();
}

void Batch::finish_copy(std::size_t i, std::exception_ptr failure) {
  active_[i] = 0;
  try {
    results_[i].run = copies_[i]->finish(std::move(failure));
  } catch (...) {
    results_[i].run = copies_[i]->last_result();
    results_[i].error = std::current_exception();
  }
}

std::vector<CopyResult> Batch::run_steps(std::int64_t steps, bool resume) {
  std::exception_ptr stage_error;
  try {
    start(steps, resume);
    advance(steps);
  } catch (...) {
    stage_error = std::current_exception();
  }
  return finish(stage_error);
}

void Batch::start(std::int64_t max_steps, bool resume) {
  if (max_steps < 0) throw ParameterError("Batch::start", "max_steps", static_cast<double>(max_steps), ">= 0");
  const std::size_t n = copies_.size();
  if (resume) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!copies_[i]->can_resume()) {
        throw ParameterError("Batch", "resume",
                             "continues the last run of every copy, and copy " + std::to_string(i) +
                                 "'s did not complete (none ran, or it stopped early, failed or was interrupted)");
      }
    }
  }
  max_steps_ = max_steps;
  // A resumed batch's stages go on counting from the last run's steps.
  if (!resume) batch_step_ = 0;
  paused_ = false;
  interrupted_ = false;
  results_.assign(n, CopyResult{});
  std::fill(active_.begin(), active_.end(), std::uint8_t{1});
  in_order_.clear();
  for (Stage& s : stages_) in_order_.push_back(&s);
  std::sort(in_order_.begin(), in_order_.end(), [](const Stage* a, const Stage* b) { return a->position < b->position; });
  step_.assign(n, 0);
  for_active([&](std::size_t i) {
    copies_[i]->begin(max_steps, resume);
    step_[i] = copies_[i]->first_step();
  });
  for (stages_initialized_ = 0; stages_initialized_ < in_order_.size(); ++stages_initialized_) {
    stage_name_ = in_order_[stages_initialized_]->slots.front()->name();
    VectorizedStage& stage = *in_order_[stages_initialized_]->impl;
    if (resume) {
      stage.resume();
    } else {
      stage.initialize();
    }
  }
}

void Batch::advance(std::int64_t steps) {
  const std::size_t end = copies_.front()->execution_order().size();
  const double dt = copies_.front()->dt();
  Stage* const first = in_order_.empty() ? nullptr : in_order_.front();
  const ScopedFlushDenormals flush(flush_denormals_);
  for (std::int64_t s = 0; s < steps; ++s) {
    if (std::none_of(active_.begin(), active_.end(), [](std::uint8_t a) { return a != 0; })) break;
    const std::int64_t k = batch_step_++;
    std::size_t from = 0;
    for (Stage* stage : in_order_) {
      if (stage == first && paused_) {
        paused_ = false;  // observe() or the previous step's pass ran this segment
      } else {
        for_active([&](std::size_t i) { segment(i, *stage, from); });
      }
      stage_name_ = stage->slots.front()->name();
      if (stage->hits.hit(k)) stage->impl->step(k, static_cast<double>(k) * dt);
      from = stage->position;
    }
    // Ctrl-C (bb::request_interrupt) ends the batch after this step, as it
    // ends a single run; read once, before the pass, so every copy stops
    // after the same step (a request raised during the pass is seen at the
    // next step's).
    const bool interrupted = interrupt_requested();
    // One pass over the copies a step: each copy finishes step k and runs
    // step k+1 up to the first stage while its memory is in cache (the
    // calls a single run makes, in its order; never past the steps asked).
    const bool next = first != nullptr && !interrupted && s + 1 < steps;
    for_active([&](std::size_t i) {
      Engine& e = *copies_[i];
      const std::int64_t own = step_[i]++;
      e.outputs(own, from, end);
      e.updates(own);
      if (!e.end_step(own)) {
        finish_copy(i, nullptr);
      } else if (next) {
        segment(i, *first, 0);
      }
    });
    paused_ = next;
    if (interrupted) {
      interrupted_ = true;
      break;
    }
  }
}

void Batch::segment(std::size_t i, Stage& stage, std::size_t from) {
  copies_[i]->outputs(step_[i], from, stage.position);
  const auto& ports = stage.slots[i]->input_ports();
  for (std::size_t p = 0; p < ports.size(); ++p) {
    const Span<const double> feed = stage.feeds[i][p];
    std::copy(feed.begin(), feed.end(), stage.inputs[p].begin() + static_cast<std::ptrdiff_t>(i * ports[p].width));
  }
}

void Batch::observe() {
  if (in_order_.empty()) throw DiagramError("Batch::observe: the batch has no vectorized block to observe through");
  if (paused_) return;
  const ScopedFlushDenormals flush(flush_denormals_);
  for_active([&](std::size_t i) { segment(i, *in_order_.front(), 0); });
  paused_ = true;
}

void Batch::restart(std::size_t copy) {
  if (copy >= copies_.size()) throw ParameterError("Batch::restart", "copy", static_cast<double>(copy), "a copy index");
  if (active_[copy] != 0) finish_copy(copy, nullptr);
  results_[copy] = CopyResult{};
  step_[copy] = 0;
  active_[copy] = 1;
  try {
    copies_[copy]->begin(max_steps_);
    if (paused_) {
      const ScopedFlushDenormals flush(flush_denormals_);
      segment(copy, *in_order_.front(), 0);
    }
  } catch (...) {
    finish_copy(copy, std::current_exception());
  }
}

std::vector<CopyResult> Batch::finish(std::exception_ptr stage_error) {
  std::string message;
  if (stage_error) {
    try {
      std::rethrow_exception(stage_error);
    } catch (const std::exception& e) {
      message = e.what();
    } catch (...) {
      message = "unknown exception";
    }
  }
  for (std::size_t i = 0; i < copies_.size(); ++i) {
    if (active_[i] == 0) continue;
    finish_copy(i, nullptr);
    if (results_[i].error) continue;
    if (stage_error) {
      results_[i].run.kind = StopKind::Error;
      results_[i].run.reason = message;
      results_[i].run.block = stage_name_;
    } else if (interrupted_) {
      results_[i].run.kind = StopKind::Interrupted;
      results_[i].run.reason = "interrupted";
    }
  }
  std::exception_ptr terminate_error;
  for (std::size_t s = stages_initialized_; s-- > 0;) {
    try {
      in_order_[s]->impl->terminate();
    } catch (...) {
      if (!terminate_error) terminate_error = std::current_exception();
    }
  }
  stages_initialized_ = 0;
  if (stage_error) std::rethrow_exception(stage_error);
  if (terminate_error) std::rethrow_exception(terminate_error);
  return results_;
}

}  // namespace bb
