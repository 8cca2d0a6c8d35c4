// BlockError: a block callback that failed during a run.
#pragma once

#include <stdexcept>
#include <string>

namespace bb {

// A block callback failed during a run. Thrown with the original exception
// nested (std::throw_with_nested), so callers can recover its type.
class BlockError : public std::runtime_error {
 public:
  BlockError(std::string block, std::string callback, double time,
             const std::string& what);
  const std::string& block() const { return block_; }
  const std::string& callback() const { return callback_; }
  double time() const { return time_; }

 private:
  std::string block_;
  std::string callback_;
  double time_;
};

}  // namespace bb
