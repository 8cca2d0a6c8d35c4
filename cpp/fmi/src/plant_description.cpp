#include "bb/fmi/plant_description.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace bb::fmi {

namespace {

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

[[noreturn]] void fail(const std::string& where, int line, const std::string& what) {
  throw std::invalid_argument(where + ":" + std::to_string(line) + ": " + what);
}

double parse_number(const std::string& where, int line, const std::string& key, const std::string& value) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE || std::isnan(v)) {
    fail(where, line, key + " = '" + value + "' is not a number");
  }
  return v;
}

}  // namespace

PlantDescription parse_plant_description(const std::string& text, const std::string& where) {
  PlantDescription d;
  d.kind.clear();
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string content = trim(raw.substr(0, raw.find('#')));
    if (content.empty()) continue;
    const auto eq = content.find('=');
    if (eq == std::string::npos) fail(where, line, "'" + content + "' is not 'key = value'");
    const std::string key = trim(content.substr(0, eq));
    const std::string value = trim(content.substr(eq + 1));
    if (key == "kind") {
      if (value != "cartpole" && value != "furuta" && value != "urdf") {
        fail(where, line, "kind = '" + value + "': expected cartpole, furuta or urdf");
      }
      d.kind = value;
    } else if (key == "dt") {
      d.dt = parse_number(where, line, key, value);
      if (!(*d.dt > 0.0) || !std::isfinite(*d.dt)) fail(where, line, "dt = " + value + ": expected a period > 0 s");
    } else if (key == "substeps") {
      const double n = parse_number(where, line, key, value);
      if (!(n >= 1.0 && n <= 1000.0) || n != std::floor(n)) {
        fail(where, line, "substeps = " + value + ": expected a whole number in [1, 1000]");
      }
      d.substeps = static_cast<int>(n);
    } else if (key == "urdf") {
      d.urdf = value;
    } else if (key == "actuated") {
      std::istringstream names(value);
      std::vector<std::string> joints;
      for (std::string j; names >> j;) joints.push_back(j);
      d.actuated = joints;
    } else if (key == "guid") {
      d.guid = value;
    } else if (key.rfind("param.", 0) == 0 && key.size() > 6) {
      d.parameters[key.substr(6)] = parse_number(where, line, key, value);
    } else {
      fail(where, line, "unknown key '" + key + "' (keys: kind, dt, substeps, urdf, actuated, guid, param.<name>)");
    }
  }
  if (d.kind.empty()) fail(where, line, "no 'kind = cartpole | furuta | urdf' line");
  if (d.kind == "urdf" && d.urdf.empty()) fail(where, line, "kind = urdf needs a 'urdf = FILE' line");
  if (d.kind != "urdf" && (!d.urdf.empty() || d.actuated)) {
    fail(where, line, "'urdf' and 'actuated' are for kind = urdf only, not " + d.kind);
  }
  return d;
}

namespace {

// plant.txt is a few hundred bytes; a bigger one is not an export's.
constexpr std::uintmax_t kMaxPlantTextBytes = 1u << 20;

// `name` (plant.txt's urdf value) as a regular file inside `resources`
// (canonical): relative, and still inside once ".." and symbolic links
// are resolved, so an FMU cannot make the runtime read /dev/zero or
// another folder's files.
std::string resolve_inside(const std::filesystem::path& resources, const std::string& name, const std::string& where) {
  namespace fs = std::filesystem;
  const fs::path relative(name);
  if (relative.is_absolute()) {
    throw std::invalid_argument(where + ": urdf = '" + name + "' is an absolute path; expected a file in " +
                                resources.string());
  }
  std::error_code ec;
  const fs::path file = fs::weakly_canonical(resources / relative, ec);
  const bool inside =
      std::mismatch(resources.begin(), resources.end(), file.begin(), file.end()).first == resources.end();
  if (ec || !inside) {
    throw std::invalid_argument(where + ": urdf = '" + name + "' is outside the FMU's resources folder " +
                                resources.string());
  }
  if (!fs::is_regular_file(file, ec)) {
    throw std::invalid_argument(where + ": urdf = '" + name + "': no such file in " + resources.string());
  }
  return file.string();
}

}  // namespace

PlantDescription read_plant_description(const std::string& resources) {
  namespace fs = std::filesystem;
  const std::string path = resources + "/plant.txt";
  std::error_code ec;
  // A regular file of bounded size: not a FIFO or device to read forever.
  if (!fs::is_regular_file(path, ec)) throw std::invalid_argument("cannot read the plant description " + path);
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec || size > kMaxPlantTextBytes) {
    throw std::invalid_argument("the plant description " + path + " is larger than " +
                                std::to_string(kMaxPlantTextBytes) + " bytes");
  }
  std::ifstream file(path);
  if (!file) throw std::invalid_argument("cannot read the plant description " + path);
  std::ostringstream text;
  text << file.rdbuf();
  PlantDescription d = parse_plant_description(text.str(), path);
  if (!d.urdf.empty()) {
    const fs::path folder = fs::canonical(resources, ec);
    if (ec) throw std::invalid_argument("cannot resolve the resources folder " + resources + ": " + ec.message());
    d.urdf = resolve_inside(folder, d.urdf, path);
  }
  return d;
}

}  // namespace bb::fmi
