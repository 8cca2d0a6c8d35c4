// A batch's log streamed to a folder while it runs, one NPY file a signal.
//
// <folder>/<channel>.npy holds every copy's log of that channel: shape
// (N, rows) float64 (a vector channel: (N, rows, width)), row j of copy i
// being what BatchResult[channel][i, j] holds; <folder>/t.npy the times
// (rows,). The files are sized for the whole run when it opens (rows: the
// rows the run records when it completes), and each copy's rows are
// written in place (pwrite, from whichever thread steps the copy) each time
// its log's chunk fills; a copy that ends early is NaN after its last row,
// as in memory. Memory: one chunk per copy (chunk_bytes), not the run.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "bb/block_api/log.hpp"
#include "bb/block_api/log_sink.hpp"

namespace bb {

class BatchLogFiles {
 public:
  BatchLogFiles(std::string folder, std::size_t copies, std::size_t chunk_bytes);
  ~BatchLogFiles();
  BatchLogFiles(const BatchLogFiles&) = delete;
  BatchLogFiles& operator=(const BatchLogFiles&) = delete;

  // Copy i's log goes here (Engine::set_log_sink(&sink(i), chunk_bytes())).
  LogSink& sink(std::size_t copy);
  std::size_t chunk_bytes() const { return chunk_bytes_; }

  // Creates (truncates) the files for a run recording `rows` rows of
  // `channels` (every copy's layout), row j at `times[j]`. LogWriteError
  // naming the file when one cannot be written.
  void open(const std::vector<LogChannel>& channels, const std::vector<double>& times);
  // Closes the files (every copy's sink finished first). LogWriteError.
  void close();
  const std::string& folder() const { return folder_; }

 private:
  class CopySink;
  struct File {
    std::string path;
    int fd = -1;
    std::size_t column = 0;  // in a log row (after the time column)
    std::size_t width = 1;
    std::size_t header_bytes = 0;
  };
  void create(File& f, const std::string& shape);  // opens (truncates) it and writes its header
  void put(const File& f, const double* values, std::size_t count, std::size_t at) const;  // at: in values

  std::string folder_;
  std::size_t copies_;
  std::size_t chunk_bytes_;
  std::size_t rows_ = 0;
  std::size_t row_width_ = 0;
  std::vector<File> files_;
  std::vector<std::unique_ptr<CopySink>> sinks_;
};

}  // namespace bb
