// Controller-side helpers for the transport tests: the PID law of
// bb::blocks::Pid (same arithmetic, so results compare bit for bit), and
// servers running in a thread.
#pragma once

#include <algorithm>
#include <atomic>
#include <functional>
#include <memory>
#include <thread>

#include "bb/transport/server.hpp"

namespace bbtest {

namespace bt = bb::transport;

// bb::blocks::Pid on phi with setpoint 0, outputs() then update() per hit.
struct PidLaw : bt::Controller {
  double kp = 100.0, ki = 20.0, kd = 20.0, n = 80.0, u_min = -30.0, u_max = 30.0;
  double integral = 0.0, derivative = 0.0, prev = 0.0;
  bool started = false;
  void start(const bt::Request& /*first*/) override {
    integral = derivative = prev = 0.0;
    started = false;
  }
  void compute(const bt::Request& r, double* out) override { out[0] = force(r); }
  double force(const bt::Request& r) {
    const double ts = r.period;
    const double e = 0.0 - r.sensors[2];
    const double e_prev = started ? prev : e;
    const double d = (derivative + kd * n * (e - e_prev)) / (1.0 + n * ts);
    const double v = kp * e + integral + d;
    const double u = std::clamp(v, u_min, u_max);
    const double step = ki * ts * e;
    const bool winding_up = (v > u_max && step > 0.0) || (v < u_min && step < 0.0);
    if (!winding_up) integral += step;
    derivative = d;
    prev = e;
    started = true;
    return u;
  }
};

// A reply of the cart-pole's shape: one force.
inline bt::Reply reply_of(std::uint64_t seq, double force, std::uint8_t flags = 0, double period = 0.0) {
  bt::Reply r;
  r.flags = flags;
  r.seq = seq;
  r.period = period;
  r.actuators[0] = force;
  return r;
}

// Runs server.serve(controller) in a thread until it returns or this is destroyed.
template <class Server>
class ServerThread {
 public:
  ServerThread(Server& server, bt::Controller& controller, bt::ServeLimits limits = {}) {
    limits.cancel = &cancel_;
    limits.max_runs = 1000;
    thread_ = std::thread([&server, &controller, limits, this] { stats_ = server.serve(controller, limits); });
  }
  ~ServerThread() { join(); }
  ServerThread(const ServerThread&) = delete;
  ServerThread& operator=(const ServerThread&) = delete;
  const bt::ServeStats& join() {
    cancel_.store(true);
    if (thread_.joinable()) thread_.join();
    return stats_;
  }

 private:
  std::atomic<bool> cancel_{false};
  bt::ServeStats stats_;
  std::thread thread_;
};

}  // namespace bbtest
