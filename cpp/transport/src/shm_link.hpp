// Shared memory, from the plant's side.
#pragma once

#include <memory>
#include <string>

#include "bb/transport/shm_channel.hpp"
#include "link.hpp"

namespace bb::transport::detail {

class ShmLink : public Link {
 public:
  ShmLink(std::string name, std::int64_t spin_ns, const Shape& shape)
      : name_(std::move(name)), spin_ns_(spin_ns), shape_(shape) {}
  void open(Clock::time_point deadline) override;
  Outcome exchange(const Request& r, Clock::time_point deadline, bool first, Reply& out,
                   TransportCounters& counters) override;
  void bye(const Request& r) noexcept override;
  void close() noexcept override { end_.reset(); }
  std::string describe() const override { return "shm '" + name_ + "'"; }

 private:
  std::string name_;
  std::int64_t spin_ns_;
  Shape shape_;  // this block's counts
  std::unique_ptr<ShmPlantEnd> end_;
};

}  // namespace bb::transport::detail
