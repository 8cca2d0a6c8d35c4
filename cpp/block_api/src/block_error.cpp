#include "bb/block_api/block_error.hpp"

#include <sstream>
#include <utility>

namespace bb {

namespace {
std::string block_message(const std::string& block, const std::string& callback, double time,
                          const std::string& what) {
  std::ostringstream os;
  os << "block '" << block << "' failed in " << callback << " at t = " << time << " s: " << what;
  return os.str();
}
}  // namespace

BlockError::BlockError(std::string block, std::string callback, double time, const std::string& what)
    : std::runtime_error(block_message(block, callback, time, what)),
      block_(std::move(block)),
      callback_(std::move(callback)),
      time_(time) {}

}  // namespace bb
