// The summary line's figures, gathered from the log rows as they stream past
// (so cartpole_sim never keeps the log in memory), then handed on to the CSV
// file, if there is one.
#pragma once

#include <cstddef>
#include <vector>

#include "bb/block_api/log.hpp"
#include "bb/block_api/log_sink.hpp"

namespace bb::app {

struct RowSummary {
  double final_phi = 0.0;
  double max_abs_phi = 0.0;
  double max_abs_force = 0.0;
};

class SummarySink : public LogSink {
 public:
  // `next` (may be null, not owned) receives every row after this sink has seen it.
  explicit SummarySink(LogSink* next) : next_(next) {}
  void begin(const std::vector<LogChannel>& channels, std::size_t row_width) override;
  void write(const double* rows, std::size_t count) override;
  void finish(std::size_t total_rows) override;
  // Over the rows written so far (the logged rows: every --log-every-th step).
  const RowSummary& summary() const { return summary_; }

 private:
  LogSink* next_;
  RowSummary summary_;
  std::size_t row_width_ = 1;
  std::size_t phi_ = 0;    // column of phi
  std::size_t force_ = 0;  // column of force
};

}  // namespace bb::app
