#include "bb/block_api/log_sink.hpp"

#include <cerrno>
#include <cstring>

#include "bb/block_api/parameter_error.hpp"

namespace bb {

namespace {
bool ends_with(const std::string& s, const char* suffix) {
  const std::size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}
}  // namespace

FileSink::~FileSink() {
  if (file_ != nullptr) std::fclose(file_);
}

void FileSink::fail(const char* what, int error) {
  throw LogWriteError("log file '" + path_ + "': " + what + " (" + std::strerror(error) + ")");
}

void FileSink::open() {
  if (file_ != nullptr) std::fclose(file_);
  file_ = std::fopen(path_.c_str(), "wb");
  if (file_ == nullptr) fail("cannot open it for writing", errno);
}

void FileSink::put(const char* bytes, std::size_t size) {
  if (std::fwrite(bytes, 1, size, file_) != size) fail("writing failed", errno);
}

void FileSink::close() {
  std::FILE* f = file_;
  file_ = nullptr;
  if (f == nullptr) return;
  // fflush reports what the buffered writes could not do (e.g. a full disk).
  const bool flushed = std::fflush(f) == 0;
  const int error = errno;
  const bool closed = std::fclose(f) == 0;
  if (!flushed) fail("writing failed", error);
  if (!closed) fail("closing failed", errno);
}

std::unique_ptr<LogSink> make_file_sink(const std::string& path) {
  if (ends_with(path, ".csv")) return std::make_unique<CsvFileSink>(path);
  if (ends_with(path, ".npy")) return std::make_unique<NpyFileSink>(path);
  throw ParameterError("run", "stream_to", "'" + path + "': expected a path ending in .csv or .npy");
}

}  // namespace bb
