#include "bb/fmi/resource_uri.hpp"

#include <stdexcept>

namespace bb::fmi {

namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

std::string resource_path(const std::string& uri) {
  const std::string scheme = "file:";
  if (uri.compare(0, scheme.size(), scheme) != 0) {
    throw std::invalid_argument("resource location '" + uri + "' is not a file: URI");
  }
  std::string rest = uri.substr(scheme.size());
  if (rest.compare(0, 2, "//") == 0) {
    const auto slash = rest.find('/', 2);
    const std::string host = rest.substr(2, slash == std::string::npos ? std::string::npos : slash - 2);
    if (!host.empty() && host != "localhost") {
      throw std::invalid_argument("resource location '" + uri + "' names host '" + host + "'; only local files are read");
    }
    rest = slash == std::string::npos ? "/" : rest.substr(slash);
  }
  if (rest.empty() || rest[0] != '/') {
    throw std::invalid_argument("resource location '" + uri + "' has no absolute path");
  }
  std::string path;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    if (rest[i] != '%') {
      path += rest[i];
      continue;
    }
    const int hi = i + 2 < rest.size() ? hex_digit(rest[i + 1]) : -1;
    const int lo = i + 2 < rest.size() ? hex_digit(rest[i + 2]) : -1;
    if (hi < 0 || lo < 0) throw std::invalid_argument("resource location '" + uri + "' has a bad percent-escape");
    path += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  return path;
}

}  // namespace bb::fmi
