#include "bb/transport/counters.hpp"

#include <sstream>

namespace bb::transport {

void TransportCounters::count(Decode d) {
  switch (d) {
    case Decode::Short:
      ++short_datagrams;
      break;
    case Decode::Long:
      ++long_datagrams;
      break;
    case Decode::BadMagic:
      ++bad_magic;
      break;
    case Decode::BadVersion:
      ++bad_version;
      break;
    case Decode::BadKind:
      ++bad_kind;
      break;
    case Decode::BadCounts:
      ++bad_counts;
      break;
    case Decode::NonFinite:
      ++non_finite;
      break;
    case Decode::Ok:
      break;
  }
}

std::vector<std::pair<std::string, std::uint64_t>> TransportCounters::items() const {
  return {{"requests", requests},
          {"replies", replies},
          {"timeouts", timeouts},
          {"refused", refused},
          {"late", late},
          {"duplicate", duplicate},
          {"out_of_order", out_of_order},
          {"unmatched", unmatched},
          {"foreign", foreign},
          {"non_finite", non_finite},
          {"malformed", malformed()},
          {"short", short_datagrams},
          {"long", long_datagrams},
          {"bad_magic", bad_magic},
          {"bad_version", bad_version},
          {"bad_kind", bad_kind},
          {"bad_counts", bad_counts}};
}

std::string TransportCounters::summary() const {
  std::ostringstream os;
  bool first = true;
  for (const auto& [key, value] : items()) {
    os << (first ? "" : " ") << key << "=" << value;
    first = false;
  }
  return os.str();
}

}  // namespace bb::transport
