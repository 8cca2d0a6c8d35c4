// What a block sees of the run in each callback.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bb/block_api/span.hpp"

namespace bb {

class Engine;

using Parameters = std::map<std::string, std::vector<double>>;

class Context {
 public:
  double time() const { return time_; }
  std::int64_t step() const { return step_; }
  double base_dt() const { return base_dt_; }
  // The block's own period in seconds (base_dt for inherited blocks).
  double sample_period() const { return sample_period_; }
  // The block's discrete state, reset to its declared initial values before
  // each run.
  Span<double> state() const { return state_; }
  const Parameters& parameters() const { return *parameters_; }
  // Ends the run after the current step completes (a stop condition, not an
  // error). The first reason given is kept.
  void request_stop(const std::string& reason);
  // Shares ownership of the engine's signal and state buffers (see
  // Engine::buffer_owner): for bindings that make views over them.
  std::shared_ptr<void> buffer_owner() const;

 private:
  friend class Engine;
  double time_ = 0.0;
  std::int64_t step_ = 0;
  double base_dt_ = 0.0;
  double sample_period_ = 0.0;
  Span<double> state_;
  const Parameters* parameters_ = nullptr;
  Engine* engine_ = nullptr;
  std::size_t block_index_ = 0;
};

}  // namespace bb
