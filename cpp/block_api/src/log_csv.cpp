// The log as CSV: the one definition of its text (header and number format).
#include <cstdio>
#include <vector>

#include "bb/block_api/log.hpp"
#include "bb/block_api/log_sink.hpp"

namespace bb {

std::string csv_header(const std::vector<LogChannel>& channels) {
  std::string out = "t";
  for (const LogChannel& c : channels) {
    if (c.width == 1) {
      out += ',' + c.name;
    } else {
      for (std::size_t i = 0; i < c.width; ++i) out += ',' + c.name + '[' + std::to_string(i) + ']';
    }
  }
  return out + '\n';
}

std::size_t format_csv_row(const double* row, std::size_t width, char* out) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < width; ++i) {
    if (i != 0) out[n++] = ',';
    // 17 significant digits: the double round-trips, and equal logs give equal bytes.
    n += static_cast<std::size_t>(std::snprintf(out + n, kCsvCharsPerValue - 1, "%.17g", row[i]));
  }
  out[n++] = '\n';
  return n;
}

void CsvFileSink::begin(const std::vector<LogChannel>& channels, std::size_t row_width) {
  row_width_ = row_width;
  line_.assign(row_width * kCsvCharsPerValue, '\0');
  open();
  const std::string header = csv_header(channels);
  put(header.data(), header.size());
}

void CsvFileSink::write(const double* rows, std::size_t count) {
  for (std::size_t r = 0; r < count; ++r) {
    put(line_.data(), format_csv_row(rows + r * row_width_, row_width_, line_.data()));
  }
}

void CsvFileSink::finish(std::size_t /*total_rows*/) { close(); }

}  // namespace bb
