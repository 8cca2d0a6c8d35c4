#include "bb/block_api/batch_log_files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <utility>

#include "bb/block_api/parameter_error.hpp"

namespace bb {

namespace {
[[noreturn]] void fail(const std::string& path, const char* what, int error) {
  throw LogWriteError("log file '" + path + "': " + what + " (" + std::strerror(error) + ")");
}
}  // namespace

// Copy i's sink: transposes each chunk (row-major rows) into each channel's
// run of values and writes it at copy i's place in that channel's file.
class BatchLogFiles::CopySink : public LogSink {
 public:
  CopySink(BatchLogFiles& files, std::size_t copy) : files_(files), copy_(copy) {}
  void begin(const std::vector<LogChannel>& /*channels*/, std::size_t row_width) override {
    if (files_.files_.empty() || row_width != files_.row_width_) {
      throw LogWriteError("batch log in '" + files_.folder_ + "': copy " + std::to_string(copy_) +
                          " logs other signals than copy 0 (or the files are not open)");
    }
    written_ = 0;
    // The largest chunk of one channel: what the engine's log hands at once.
    values_.assign(std::max<std::size_t>(1, files_.chunk_bytes_ / sizeof(double)), 0.0);
  }
  void write(const double* rows, std::size_t count) override {
    const std::size_t width = files_.row_width_;
    count = std::min(count, files_.rows_ - std::min(written_, files_.rows_));  // never past the run's rows
    for (const File& f : files_.files_) {
      double* out = values_.data();
      for (std::size_t r = 0; r < count; ++r) {
        const double* row = rows + r * width + 1 + f.column;
        for (std::size_t e = 0; e < f.width; ++e) *out++ = row[e];
      }
      files_.put(f, values_.data(), count * f.width, (copy_ * files_.rows_ + written_) * f.width);
    }
    written_ += count;
  }
  void finish(std::size_t /*total_rows*/) override {
    // The rows this copy did not reach: NaN, as in memory.
    std::fill(values_.begin(), values_.end(), std::numeric_limits<double>::quiet_NaN());
    for (const File& f : files_.files_) {
      for (std::size_t row = written_; row < files_.rows_;) {
        const std::size_t count = std::min(files_.rows_ - row, values_.size() / f.width);
        files_.put(f, values_.data(), count * f.width, (copy_ * files_.rows_ + row) * f.width);
        row += count;
      }
    }
  }

 private:
  BatchLogFiles& files_;
  std::size_t copy_;
  std::size_t written_ = 0;
  std::vector<double> values_;  // one channel's values of a chunk, reserved by begin()
};

BatchLogFiles::BatchLogFiles(std::string folder, std::size_t copies, std::size_t chunk_bytes)
    : folder_(std::move(folder)), copies_(copies), chunk_bytes_(chunk_bytes) {
  for (std::size_t i = 0; i < copies_; ++i) sinks_.push_back(std::make_unique<CopySink>(*this, i));
}

BatchLogFiles::~BatchLogFiles() {
  for (File& f : files_) {
    if (f.fd >= 0) ::close(f.fd);
  }
}

LogSink& BatchLogFiles::sink(std::size_t copy) { return *sinks_.at(copy); }

void BatchLogFiles::put(const File& f, const double* values, std::size_t count, std::size_t at) const {
  const char* bytes = reinterpret_cast<const char*>(values);
  std::size_t left = count * sizeof(double);
  auto offset = static_cast<off_t>(f.header_bytes + at * sizeof(double));
  while (left > 0) {
    const ssize_t n = ::pwrite(f.fd, bytes, left, offset);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(f.path, "writing failed", n < 0 ? errno : ENOSPC);
    bytes += n;
    left -= static_cast<std::size_t>(n);
    offset += n;
  }
}

void BatchLogFiles::create(File& f, const std::string& shape) {
  f.fd = ::open(f.path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (f.fd < 0) fail(f.path, "cannot open it for writing", errno);
  const std::string header = npy_header("'<f8'", shape);
  if (::pwrite(f.fd, header.data(), header.size(), 0) != static_cast<ssize_t>(header.size())) {
    fail(f.path, "writing failed", errno);
  }
  f.header_bytes = header.size();
}

void BatchLogFiles::open(const std::vector<LogChannel>& channels, const std::vector<double>& times) {
  close();
  rows_ = times.size();
  row_width_ = 1;
  for (const LogChannel& c : channels) row_width_ += c.width;
  for (const LogChannel& c : channels) {
    if (c.name == "t" || c.name.empty() || c.name.find('/') != std::string::npos) {
      throw ParameterError("Batch.run", "stream_to",
                           "signal '" + c.name + "' cannot name a file in '" + folder_ + "' (rename it in log=)");
    }
    files_.push_back(File{folder_ + "/" + c.name + ".npy", -1, c.column, c.width, 0});
  }
  const std::string n = std::to_string(copies_), rows = std::to_string(rows_);
  for (File& f : files_) create(f, "(" + n + ", " + rows + (f.width == 1 ? ")" : ", " + std::to_string(f.width) + ")"));
  File t{folder_ + "/t.npy", -1, 0, 1, 0};
  create(t, "(" + rows + ",)");
  try {
    put(t, times.data(), times.size(), 0);
  } catch (...) {
    ::close(t.fd);
    throw;
  }
  if (::close(t.fd) != 0) fail(t.path, "closing failed", errno);
}

void BatchLogFiles::close() {
  std::string error;
  for (File& f : files_) {
    if (f.fd >= 0 && ::close(f.fd) != 0 && error.empty()) error = "log file '" + f.path + "': closing failed";
    f.fd = -1;
  }
  files_.clear();
  if (!error.empty()) throw LogWriteError(error);
}

}  // namespace bb
