#include "bb/transport/server.hpp"

#include "serve_timing.hpp"

#include <algorithm>
#include <cmath>

namespace bb::transport {

using detail::next_wait;
using detail::idle_deadline_from_now;

ServeStats ShmServer::serve(Controller& controller, const ServeLimits& limits) {
  ServeStats stats;
  std::uint64_t byes = 0;
  bool in_run = false;
  const auto spin_ns = static_cast<std::int64_t>(std::llround(limits.spin * 1e9));
  Clock::time_point idle_deadline = idle_deadline_from_now(limits);
  auto finish = [&](ServeEnd e) {
    if (in_run) controller.stop();
    stats.end = e;
    return stats;
  };
  for (;;) {
    if (limits.cancel != nullptr && limits.cancel->load()) return finish(ServeEnd::Cancelled);
    const Clock::time_point wait_until = next_wait(idle_deadline, limits);
    Request r;
    std::uint32_t n = 0;
    const ShmControllerEnd::Wait w = end_.wait_request(wait_until, spin_ns, r, n);
    if (w == ShmControllerEnd::Wait::PlantGone) return finish(ServeEnd::PlantGone);
    if (w == ShmControllerEnd::Wait::Interrupted) return finish(ServeEnd::Interrupted);
    if (w == ShmControllerEnd::Wait::Timeout) {
      if (Clock::now() >= idle_deadline) return finish(ServeEnd::Idle);
      continue;
    }
    idle_deadline = idle_deadline_from_now(limits);
    if (r.kind == MessageKind::Bye) {
      if (!in_run) continue;
      controller.stop();
      in_run = false;
      if (++byes >= limits.max_runs) return finish(ServeEnd::Bye);
      continue;
    }
    detail::settle_request_period(r, controller);
    if ((r.flags & kFlagFirstHit) != 0 || !in_run) {
      if (in_run) controller.stop();
      controller.start(r);
      in_run = true;
      ++stats.runs;
    }
    Reply reply;
    reply.shape = end_.shape();
    controller.compute(r, reply.actuators.data());
    reply.period = controller.sample_period();
    end_.reply(n, reply);
    if (++stats.requests >= limits.max_requests) return finish(ServeEnd::MaxRequests);
  }
}

}  // namespace bb::transport
