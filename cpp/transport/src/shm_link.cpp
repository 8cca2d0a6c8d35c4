#include "shm_link.hpp"

#include <cmath>
#include <thread>

#include "bb/block_api/interrupt.hpp"
#include "bb/transport/errors.hpp"

namespace bb::transport::detail {

void ShmLink::open(Clock::time_point deadline) {
  end_.reset();
  std::string last_error = "the segment does not exist";
  for (;;) {
    std::optional<ShmSegment> segment = ShmSegment::open_if_exists(name_);  // throws if it is not usable
    if (segment) {
      const ShmLayout& s = segment->layout();
      if (s.state.load() == kShmReady && process_alive(s.controller_pid)) {
        const Shape theirs{s.sensor_count, s.actuator_count};
        if (theirs != shape_) {
          throw TransportError("shm '" + name_ + "': the controller made the segment for " + to_string(theirs) +
                               "; this block sends and expects " + to_string(shape_) +
                               " (give both ends the same sensors and actuators)");
        }
        end_ = std::make_unique<ShmPlantEnd>(std::move(*segment));
        return;
      }
      last_error = "the controller that made it (process " + std::to_string(s.controller_pid) + ") is gone";
    }
    if (Clock::now() >= deadline) {
      throw TransportError("shm '" + name_ + "': no controller: " + last_error +
                           " (start it first, e.g. python -m blockbridge.transport --shm " + name_.substr(1) +
                           " --controller MODULE:CLASS)");
    }
    if (interrupt_requested()) throw RunInterrupted();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

Outcome ShmLink::exchange(const Request& r, Clock::time_point deadline, bool /*first*/, Reply& out,
                          TransportCounters& counters) {
  const std::uint32_t n = end_->post(r);
  switch (end_->wait_reply(n, deadline, spin_ns_, out, counters)) {
    case ShmPlantEnd::Wait::Reply:
      out.seq = r.seq;
      for (std::size_t i = 0; i < shape_.actuators; ++i) {
        if (!std::isfinite(out.actuators[i])) {
          ++counters.non_finite;
          break;
        }
      }
      return Outcome::Reply;
    case ShmPlantEnd::Wait::Timeout:
      return Outcome::Timeout;
    case ShmPlantEnd::Wait::Interrupted:
      return Outcome::Interrupted;
    case ShmPlantEnd::Wait::ControllerGone:
      break;
  }
  return Outcome::PeerGone;
}

void ShmLink::bye(const Request& r) noexcept {
  if (!end_) return;
  Request b = r;
  b.kind = MessageKind::Bye;
  b.flags = 0;
  end_->post(b);
}

}  // namespace bb::transport::detail
