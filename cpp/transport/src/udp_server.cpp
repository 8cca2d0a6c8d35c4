#include "bb/transport/server.hpp"

#include "serve_timing.hpp"

#include <algorithm>
#include <array>

namespace bb::transport {

const char* to_string(ServeEnd e) {
  switch (e) {
    case ServeEnd::Bye:
      return "bye";
    case ServeEnd::MaxRequests:
      return "max requests";
    case ServeEnd::Idle:
      return "idle";
    case ServeEnd::PlantGone:
      return "plant gone";
    case ServeEnd::Cancelled:
      return "cancelled";
    case ServeEnd::Interrupted:
      return "interrupted";
  }
  return "?";
}

using detail::next_wait;
using detail::idle_deadline_from_now;

ServeStats UdpServer::serve(Controller& controller, const ServeLimits& limits) {
  ServeStats stats;
  std::uint64_t byes = 0;
  std::array<std::uint8_t, kMaxDatagram> in{};
  std::array<std::uint8_t, kMaxDatagram> out{};
  std::size_t out_size = 0;
  bool in_run = false, answered = false;
  std::uint64_t last_seq = 0;
  std::int64_t raw_step = 0;
  Endpoint plant;  // the peer of the live run: nobody else may start one while it lasts
  Clock::time_point heard{};  // when the plant last sent something
  const Clock::duration silence =
      framed_ ? Clock::duration(detail::kSessionSilenceFramed) : Clock::duration(detail::kSessionSilenceRaw);
  Clock::time_point idle_deadline = idle_deadline_from_now(limits);
  auto finish = [&](ServeEnd e) {
    if (in_run) controller.stop();
    in_run = false;
    stats.end = e;
    return stats;
  };
  for (;;) {
    if (limits.cancel != nullptr && limits.cancel->load()) return finish(ServeEnd::Cancelled);
    const Clock::time_point wait_until = next_wait(idle_deadline, limits);
    std::size_t n = 0;
    Endpoint from;
    const UdpSocket::Status s = socket_.receive(in.data(), in.size(), n, from, wait_until);
    if (s == UdpSocket::Status::Interrupted) return finish(ServeEnd::Interrupted);
    if (s != UdpSocket::Status::Ok) {
      if (Clock::now() >= idle_deadline) return finish(ServeEnd::Idle);
      continue;  // a refusal of an earlier reply, or a cancel poll
    }
    Request r;
    const Decode d = decode_request(in.data(), n, framed_, shape_, r);
    if (framed_ && d == Decode::BadCounts && (!in_run || from == plant)) {
      // Tell the plant what this side has (it fails naming both); no run starts.
      stats.dropped.count(d);
      Reply refusal;
      refusal.seq = r.seq;
      refusal.shape = shape_;
      refusal.period = controller.sample_period();
      socket_.send_to(out.data(), encode_reply(refusal, true, out.data()), from);
      answered = false;
      continue;
    }
    if (d != Decode::Ok) {
      stats.dropped.count(d);
      continue;
    }
    if (r.kind == MessageKind::Probe) continue;  // it only checks that this port is open
    if (in_run && from != plant && Clock::now() - heard < silence) {
      ++stats.dropped.foreign;  // a first hit too: a live run is not taken over
      continue;
    }
    const bool new_plant = !in_run || from != plant;
    heard = Clock::now();
    idle_deadline = idle_deadline_from_now(limits);
    if (r.kind == MessageKind::Bye) {
      if (!in_run) continue;
      controller.stop();
      in_run = false;
      answered = false;
      if (++byes >= limits.max_runs) return finish(ServeEnd::Bye);
      continue;
    }
    if (framed_ && answered && r.seq == last_seq) {  // the plant sent it again: same answer
      socket_.send_to(out.data(), out_size, from);
      ++stats.resent;
      continue;
    }
    if (framed_ && answered && r.seq < last_seq && (r.flags & kFlagFirstHit) == 0) {
      ++stats.dropped.late;  // stale
      continue;
    }
    if (!framed_) {
      if (new_plant) {
        raw_step = 0;
        r.flags = kFlagFirstHit;
      }
      r.step = raw_step++;
      r.period = r.dt = limits.raw_period;
      r.t = static_cast<double>(r.step) * limits.raw_period;
    }
    if (framed_) detail::settle_request_period(r, controller);
    if ((r.flags & kFlagFirstHit) != 0 || !in_run) {
      if (in_run) controller.stop();
      controller.start(r);
      in_run = true;
      plant = from;
      ++stats.runs;
    }
    Reply reply;
    reply.seq = r.seq;
    reply.shape = shape_;
    controller.compute(r, reply.actuators.data());
    reply.period = controller.sample_period();
    out_size = encode_reply(reply, framed_, out.data());
    socket_.send_to(out.data(), out_size, from);
    answered = true;
    last_seq = r.seq;
    if (++stats.requests >= limits.max_requests) return finish(ServeEnd::MaxRequests);
  }
}

}  // namespace bb::transport
