// Signal log: one row per recorded major step, storage reserved before the run.
//
// Every `every`-th step is recorded (decimation; 1 = every step, rows are
// steps 0, every, 2 every, ...). In memory the whole run is reserved up front
// (at most kMaxBytes); with a LogSink only one chunk is, and full chunks go to
// the sink, so a run may be longer than memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "bb/block_api/log_sink.hpp"

namespace bb {

struct LogChannel {
  std::string name;
  const double* source;  // engine-owned output buffer or block probe
  std::size_t width;
  std::size_t column;  // first column in a row (after the time column)
};

class Log {
 public:
  void clear_channels();
  void add_channel(std::string name, const double* source, std::size_t width);
  // Record every `every`-th step from the next run on (ParameterError unless >= 1).
  void set_every(std::int64_t every);
  std::int64_t every() const { return static_cast<std::int64_t>(every_); }
  // Rows go to `sink` (not owned; nullptr: kept in memory) from the next run on.
  void set_sink(LogSink* sink) { sink_ = sink; }
  // The buffer a sink's chunks are handed in (default kChunkBytes; a batch
  // of N copies streaming takes less each).
  void set_chunk_bytes(std::size_t bytes) { chunk_bytes_ = bytes; }
  LogSink* sink() const { return sink_; }

  // Starts a run of `steps` steps: forgets earlier rows and reserves what the
  // run will record (in memory) or one chunk (with a sink, whose begin() it
  // calls); the only allocation. ParameterError past kMaxBytes in memory;
  // nothing is reserved without channels.
  // keep_phase: the decimation goes on from the last run's (a resumed run:
  // rows stay at steps 0, every, 2 every, ... of the runs together).
  void reserve(std::size_t steps, bool keep_phase = false);
  // The ParameterError reserve(steps) would raise, if any, without reserving:
  // lets a caller refuse a run that cannot keep its log before it starts.
  void check_fits(std::size_t steps) const;
  static constexpr double kMaxBytes = 4.0 * (1u << 30);
  static constexpr std::size_t kChunkBytes = std::size_t{1} << 20;

  // Copies every channel's current value if this step is recorded; never
  // allocates (a full in-memory log stops recording rather than grow).
  // False once writing to the sink failed (see write_error()).
  bool record(double t) {
    if (skip_ != 0) {
      --skip_;
      return true;
    }
    skip_ = every_ - 1;
    if (rows_ == capacity_) {
      if (capacity_ == 0 || sink_ == nullptr) return true;  // nothing logged, or full: never grows
      if (!flush()) return false;
    }
    double* row = &data_[rows_ * row_width_];
    row[0] = t;
    for (const LogChannel& c : channels_) {
      for (std::size_t i = 0; i < c.width; ++i) row[1 + c.column + i] = c.source[i];
    }
    ++rows_;
    ++total_rows_;
    return true;
  }
  // Ends the run: the rows still buffered go to the sink, which is closed.
  // False if that (or an earlier write) failed. Without a sink: true.
  bool finish();
  const std::string& write_error() const { return write_error_; }

  // Rows held in memory (with a sink: those not yet written).
  std::size_t rows() const { return rows_; }
  // Rows recorded this run, in memory and written to the sink.
  std::size_t total_rows() const { return total_rows_; }
  const std::vector<LogChannel>& channels() const { return channels_; }
  // Time column and one channel (element `element` of it), copied out.
  std::vector<double> time() const;
  std::vector<double> column(const std::string& channel, std::size_t element = 0) const;
  bool has_channel(const std::string& channel) const;
  // Row-major data: rows() x (1 + total channel width), time first; the
  // vector may be longer (it was reserved for the whole run).
  const std::vector<double>& data() const { return data_; }
  // Moves the storage out (no copy); the log is empty afterwards.
  std::vector<double> take_data();
  std::size_t row_width() const { return row_width_; }
  // CSV with a header line; vector channels become name[0], name[1], ...
  // Numbers are written with 17 significant digits, so equal logs give
  // equal bytes (the same bytes as CsvFileSink).
  void write_csv(std::ostream& out) const;

 private:
  const LogChannel& channel(const std::string& name) const;
  std::size_t capacity_for(std::size_t steps) const;  // rows a run of `steps` keeps in memory at once
  bool flush();  // the buffered rows to the sink; false (and write_error_) on failure
  std::vector<LogChannel> channels_;
  std::size_t row_width_ = 1;
  std::size_t rows_ = 0;
  std::size_t total_rows_ = 0;
  std::size_t capacity_ = 0;
  std::size_t every_ = 1;
  std::size_t skip_ = 0;  // steps to skip before the next recorded one
  LogSink* sink_ = nullptr;
  std::size_t chunk_bytes_ = kChunkBytes;
  bool sink_open_ = false;
  std::string write_error_;
  std::vector<double> data_;
};

}  // namespace bb
