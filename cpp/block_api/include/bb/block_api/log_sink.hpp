// Where a run's log goes when it should not (or cannot) stay in memory.
//
// With a sink the log keeps one chunk of rows in a buffer reserved before the
// run and hands it to the sink each time it fills, and once more when the run
// ends (completed, stopped, interrupted or failed alike), so memory stays at
// one chunk however long the run. Writing a chunk must not allocate: the
// step loop calls it.
#pragma once

#include <cstddef>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace bb {

struct LogChannel;

// Writing the log failed (the disk is full, the path cannot be opened, ...).
// The message names the file and the reason.
class LogWriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class LogSink {
 public:
  virtual ~LogSink() = default;
  // Before the first row, with the row layout (time first). Throws LogWriteError.
  virtual void begin(const std::vector<LogChannel>& channels, std::size_t row_width) = 0;
  // `count` rows, row-major, row_width values each. Throws LogWriteError.
  virtual void write(const double* rows, std::size_t count) = 0;
  // After the last row; `total_rows` were written. Flushes and closes; throws
  // LogWriteError. Also called after a failed write, to close the file.
  virtual void finish(std::size_t total_rows) = 0;
};

// A file opened by begin() (which truncates it), closed by finish(); write
// errors name the path and errno's reason.
class FileSink : public LogSink {
 public:
  explicit FileSink(std::string path) : path_(std::move(path)) {}
  ~FileSink() override;
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;
  const std::string& path() const { return path_; }

 protected:
  void open();
  void put(const char* bytes, std::size_t size);  // throws LogWriteError
  void close();                                   // flushes; throws LogWriteError
  [[noreturn]] void fail(const char* what, int error);
  std::FILE* file_ = nullptr;

 private:
  std::string path_;
};

// CSV: a header line (vector channels as name[0], name[1], ...), then one line
// per row, numbers with 17 significant digits (the bytes Log::write_csv and
// blockbridge's Result.to_csv write).
class CsvFileSink : public FileSink {
 public:
  using FileSink::FileSink;
  void begin(const std::vector<LogChannel>& channels, std::size_t row_width) override;
  void write(const double* rows, std::size_t count) override;
  void finish(std::size_t total_rows) override;

 private:
  std::size_t row_width_ = 1;
  std::vector<char> line_;  // one formatted row, sized by begin()
};

// NPY (numpy's format, version 1.0): one structured array with a float64
// field per channel (a vector channel is a subarray field), time first: the
// log's row layout exactly, so `numpy.load(path, mmap_mode="r")["phi"]` maps
// it without reading it. The row count in the header is written at finish.
class NpyFileSink : public FileSink {
 public:
  using FileSink::FileSink;
  void begin(const std::vector<LogChannel>& channels, std::size_t row_width) override;
  void write(const double* rows, std::size_t count) override;
  void finish(std::size_t total_rows) override;

 private:
  std::string header(std::size_t rows) const;
  std::string descr_;
  std::size_t row_width_ = 1;
  std::size_t header_size_ = 0;
};

// An NPY 1.0 header, as numpy.save writes it: the magic, the dict with
// `descr` (e.g. "'<f8'") and `shape` (e.g. "(3, 100)"), padded to 64 bytes;
// `growth` spaces more leave room for a longer shape written in place later.
std::string npy_header(const std::string& descr, const std::string& shape, std::size_t growth = 0);

// CsvFileSink for a path ending in .csv, NpyFileSink for .npy; ParameterError
// otherwise.
std::unique_ptr<LogSink> make_file_sink(const std::string& path);

// The CSV text, defined once: the header line and one row (values
// comma-separated, then a newline; returns the characters written to `out`,
// which must hold kCsvCharsPerValue per value).
std::string csv_header(const std::vector<LogChannel>& channels);
constexpr std::size_t kCsvCharsPerValue = 32;
std::size_t format_csv_row(const double* row, std::size_t width, char* out);

}  // namespace bb
