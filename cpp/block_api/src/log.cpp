#include "bb/block_api/log.hpp"

#include <algorithm>
#include <cstdio>

#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/parameter_error.hpp"

namespace bb {

void Log::clear_channels() {
  channels_.clear();
  row_width_ = 1;
  rows_ = total_rows_ = capacity_ = 0;
  data_.clear();
}

void Log::add_channel(std::string name, const double* source, std::size_t width) {
  if (has_channel(name)) throw DiagramError("log channel '" + name + "' is added twice");
  channels_.push_back({std::move(name), source, width, row_width_ - 1});
  row_width_ += width;
}

void Log::set_every(std::int64_t every) {
  if (every < 1) {
    throw ParameterError("run", "log_every", static_cast<double>(every), "a whole number of steps >= 1");
  }
  every_ = static_cast<std::size_t>(every);
}

std::size_t Log::capacity_for(std::size_t steps) const {
  const std::size_t recorded = steps / every_ + (steps % every_ != 0 ? 1 : 0);
  // With nothing to log, keep no rows at all (a long run must not reserve
  // a time column it does not need).
  if (channels_.empty()) return 0;
  if (sink_ != nullptr) {
    return std::min(recorded, std::max<std::size_t>(1, chunk_bytes_ / (row_width_ * sizeof(double))));
  }
  return recorded;
}

void Log::check_fits(std::size_t steps) const {
  const double bytes = static_cast<double>(capacity_for(steps)) * static_cast<double>(row_width_) * sizeof(double);
  if (bytes > kMaxBytes) {
    char msg[320];
    std::snprintf(msg, sizeof msg,
                  "logging %zu values every %zu step(s) for %zu steps needs %.1f GiB in memory (limit %.0f "
                  "GiB): log fewer signals, decimate (log_every) or stream the log to a file",
                  row_width_ - 1, every_, steps, bytes / (1u << 30), kMaxBytes / (1u << 30));
    throw ParameterError("log", "rows", msg);
  }
}

void Log::reserve(std::size_t steps, bool keep_phase) {
  rows_ = 0;
  total_rows_ = 0;
  if (!keep_phase) skip_ = 0;
  write_error_.clear();
  sink_open_ = false;
  check_fits(steps);
  capacity_ = capacity_for(steps);
  data_.assign(capacity_ * row_width_, 0.0);
  if (sink_ != nullptr) {
    sink_->begin(channels_, row_width_);  // opens (truncates) the file
    sink_open_ = true;
  }
}

bool Log::flush() {
  if (!write_error_.empty()) return false;
  try {
    if (rows_ != 0) sink_->write(data_.data(), rows_);
    rows_ = 0;
    return true;
  } catch (const LogWriteError& e) {
    write_error_ = e.what();
    return false;
  }
}

bool Log::finish() {
  if (sink_ == nullptr || !sink_open_) return true;
  sink_open_ = false;
  const bool flushed = flush();
  try {
    sink_->finish(total_rows_ - rows_);
  } catch (const LogWriteError& e) {
    if (write_error_.empty()) write_error_ = e.what();
    return false;
  }
  return flushed;
}

std::vector<double> Log::take_data() {
  std::vector<double> out = std::move(data_);
  data_.clear();
  rows_ = 0;
  capacity_ = 0;
  return out;
}

bool Log::has_channel(const std::string& name) const {
  for (const LogChannel& c : channels_) {
    if (c.name == name) return true;
  }
  return false;
}

const LogChannel& Log::channel(const std::string& name) const {
  for (const LogChannel& c : channels_) {
    if (c.name == name) return c;
  }
  std::string known;
  for (const LogChannel& c : channels_) known += " '" + c.name + "'";
  throw DiagramError("no log channel named '" + name + "' (logged:" + (known.empty() ? " none" : known) + ")");
}

std::vector<double> Log::time() const {
  std::vector<double> out(rows_);
  for (std::size_t r = 0; r < rows_; ++r) out[r] = data_[r * row_width_];
  return out;
}

std::vector<double> Log::column(const std::string& name, std::size_t element) const {
  const LogChannel& c = channel(name);
  if (element >= c.width) {
    throw DiagramError("log channel '" + name + "' has width " + std::to_string(c.width) +
                       "; element " + std::to_string(element) + " does not exist");
  }
  std::vector<double> out(rows_);
  for (std::size_t r = 0; r < rows_; ++r) out[r] = data_[r * row_width_ + 1 + c.column + element];
  return out;
}

void Log::write_csv(std::ostream& out) const {
  out << csv_header(channels_);
  std::vector<char> line(row_width_ * kCsvCharsPerValue);
  for (std::size_t r = 0; r < rows_; ++r) {
    out.write(line.data(), static_cast<std::streamsize>(format_csv_row(&data_[r * row_width_], row_width_, line.data())));
  }
}

}  // namespace bb
