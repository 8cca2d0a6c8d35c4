// The log as an NPY file (numpy's format 1.0): a structured array whose
// records are the log's rows. The header is what numpy.save writes for the
// same array, so the file is byte for byte numpy's own.
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <string>

#include "bb/block_api/log.hpp"
#include "bb/block_api/log_sink.hpp"

namespace bb {

namespace {
constexpr std::size_t kAlign = 64;          // numpy's ARRAY_ALIGN
constexpr std::size_t kGrowthDigits = 21;   // numpy's GROWTH_AXIS_MAX_DIGITS: room for any row count
constexpr char kMagic[] = "\x93NUMPY\x01\x00";  // version 1.0
constexpr std::size_t kMagicSize = sizeof kMagic - 1;

// A Python string literal, as repr() writes an ASCII name.
std::string py_repr(const std::string& s) {
  const char quote = s.find('\'') != std::string::npos && s.find('"') == std::string::npos ? '"' : '\'';
  std::string out(1, quote);
  for (char c : s) {
    if (c == '\\' || c == quote) out += '\\';
    out += c;
  }
  return out + quote;
}
}  // namespace

std::string npy_header(const std::string& descr, const std::string& shape, std::size_t growth) {
  std::string dict = "{'descr': " + descr + ", 'fortran_order': False, 'shape': " + shape + ", }";
  dict.append(growth, ' ');
  const std::size_t length = dict.size() + 1;  // + the final newline
  const std::size_t pad = kAlign - (kMagicSize + 2 + length) % kAlign;
  dict.append(pad, ' ');
  dict += '\n';
  const std::size_t stored = dict.size();
  std::string out(kMagic, kMagicSize);
  out += static_cast<char>(stored & 0xff);
  out += static_cast<char>((stored >> 8) & 0xff);
  return out + dict;
}

std::string NpyFileSink::header(std::size_t rows) const {
  const std::string count = std::to_string(rows);
  return npy_header(descr_, "(" + count + ",)", kGrowthDigits > count.size() ? kGrowthDigits - count.size() : 0);
}

void NpyFileSink::begin(const std::vector<LogChannel>& channels, std::size_t row_width) {
  row_width_ = row_width;
  descr_ = "[('t', '<f8')";
  for (const LogChannel& c : channels) {
    descr_ += ", (" + py_repr(c.name) + ", '<f8'";
    if (c.width != 1) descr_ += ", (" + std::to_string(c.width) + ",)";
    descr_ += ')';
  }
  descr_ += ']';
  const std::string h = header(0);
  if (h.size() - kMagicSize - 2 > 0xffff) {
    throw LogWriteError("log file '" + path() + "': too many channels for an NPY 1.0 header");
  }
  header_size_ = h.size();
  open();
  put(h.data(), h.size());
}

void NpyFileSink::write(const double* rows, std::size_t count) {
  // The rows are the records: float64, little-endian on every platform we build for.
  static_assert(sizeof(double) == 8, "NPY '<f8' is an 8-byte double");
  put(reinterpret_cast<const char*>(rows), count * row_width_ * sizeof(double));
}

void NpyFileSink::finish(std::size_t total_rows) {
  if (file_ != nullptr) {
    // The row count is known now: rewrite the header in place (same size).
    const std::string h = header(total_rows);
    if (std::fflush(file_) != 0 || std::fseek(file_, 0, SEEK_SET) != 0) fail("writing failed", errno);
    put(h.data(), header_size_);
  }
  close();
}

}  // namespace bb
