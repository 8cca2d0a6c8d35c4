#include "summary_sink.hpp"

#include <algorithm>
#include <cmath>

#include "bb/block_api/diagram_error.hpp"

namespace bb::app {

namespace {
std::size_t column_of(const std::vector<LogChannel>& channels, const char* name) {
  for (const LogChannel& c : channels) {
    if (c.name == name) return 1 + c.column;
  }
  throw DiagramError(std::string("cartpole_sim's summary needs the logged channel '") + name + "'");
}
}  // namespace

void SummarySink::begin(const std::vector<LogChannel>& channels, std::size_t row_width) {
  row_width_ = row_width;
  phi_ = column_of(channels, "phi");
  force_ = column_of(channels, "force");
  summary_ = RowSummary{};
  if (next_ != nullptr) next_->begin(channels, row_width);
}

void SummarySink::write(const double* rows, std::size_t count) {
  for (std::size_t r = 0; r < count; ++r) {
    const double* row = rows + r * row_width_;
    summary_.max_abs_phi = std::max(summary_.max_abs_phi, std::fabs(row[phi_]));
    summary_.max_abs_force = std::max(summary_.max_abs_force, std::fabs(row[force_]));
    summary_.final_phi = row[phi_];
  }
  if (next_ != nullptr) next_->write(rows, count);
}

void SummarySink::finish(std::size_t total_rows) {
  if (next_ != nullptr) next_->finish(total_rows);
}

}  // namespace bb::app
