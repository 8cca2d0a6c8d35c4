// ExternalController in a closed loop with the ODE plant: the same
// trajectory as the in-process PID, timeout policies, dropped datagrams,
// non-finite replies, a peer that dies.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <set>

#include "bb/block_api/block_error.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/block_api/interrupt.hpp"
#include "bb/block_api/non_finite_signal_error.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/blocks/pid.hpp"
#include "bb/presets/cartpole/cartpole.hpp"
#include "bb/transport/deadline.hpp"
#include "bb/transport/errors.hpp"
#include "bb/transport/external_controller.hpp"
#include "bb/transport/shm_channel.hpp"
#include "transport_peers.hpp"

namespace bt = bb::transport;
using bbtest::PidLaw;
using bbtest::ServerThread;
using namespace std::chrono_literals;

namespace {
constexpr std::int64_t kSteps = 2001;  // 2 s at 1 ms

bb::CartPoleOptions plant_options(double tip_impulse = 0.5) {
  bb::CartPoleOptions o;
  o.initial.phi = 0.1;
  o.force_limit = 40.0;
  o.disturbances.push_back(bb::tip_impulse(0.5, tip_impulse));
  return o;
}

struct Loop {
  bb::Diagram d;
  bb::CartPole* plant = nullptr;
  bt::ExternalController* external = nullptr;
  std::unique_ptr<bb::Engine> engine;
};

void finish(Loop& loop, bb::Block& controller, const std::string& out) {
  loop.d.connect(controller, out, *loop.plant, "force");
  loop.engine = std::make_unique<bb::Engine>(loop.d);
  for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) loop.engine->log_output(*loop.plant, s);
  loop.engine->log_probe(*loop.plant, "force_applied", "force");
}

std::unique_ptr<Loop> in_process_pid() {
  auto loop = std::make_unique<Loop>();
  loop->plant = &loop->d.emplace<bb::CartPole>(plant_options());
  bb::blocks::PidOptions o;
  o.kp = 100;
  o.ki = 20;
  o.kd = 20;
  o.n = 80;
  o.u_min = -30;
  o.u_max = 30;
  auto& pid = loop->d.emplace<bb::blocks::Pid>(o);
  loop->d.connect(*loop->plant, "phi", pid, "phi");
  finish(*loop, pid, "force");
  return loop;
}

std::unique_ptr<Loop> external(bt::ExternalControllerOptions o, const bb::CartPoleOptions& plant = plant_options()) {
  auto loop = std::make_unique<Loop>();
  loop->plant = &loop->d.emplace<bb::CartPole>(plant);
  loop->external = &loop->d.emplace<bt::ExternalController>(std::move(o), "ext");
  for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) loop->d.connect(*loop->plant, s, *loop->external, s);
  finish(*loop, *loop->external, "force");
  return loop;
}

bt::ExternalControllerOptions udp_to(const bt::Endpoint& peer, bool framed) {
  bt::ExternalControllerOptions o;
  o.remote = peer.to_string();
  o.framed = framed;
  o.timeout = 2.0;
  return o;
}

void expect_same_bits(const bb::Log& a, const bb::Log& b) {
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.row_width(), b.row_width());
  const std::size_t n = a.rows() * a.row_width();
  EXPECT_EQ(std::memcmp(a.data().data(), b.data().data(), n * sizeof(double)), 0);
}

std::string nested_message(const bb::BlockError& e) {
  try {
    std::rethrow_if_nested(e);
  } catch (const std::exception& inner) {
    return inner.what();
  }
  return "";
}

// A hand-written framed peer: per request, `reply(step)` says what to do.
struct Action {
  bool answer = true;
  double force = 0.0;
  std::chrono::milliseconds delay{0};
  bool junk = false;  // send every kind of bad datagram first
  bool duplicate = false;  // send the answer twice
};

class ScriptedPeer {
 public:
  explicit ScriptedPeer(std::function<Action(std::int64_t)> script, bool framed = true)
      : script_(std::move(script)), framed_(framed) {
    thread_ = std::thread([this] { loop(); });
  }
  ~ScriptedPeer() {
    stop_.store(true);
    thread_.join();
  }
  bt::Endpoint endpoint() const { return at_; }
  // From the script: close the socket after this answer (as if the process died).
  void die() { closed_.store(true); }
  // How many requests were answered (every copy sent).
  std::int64_t answered() const { return answered_.load(); }

 private:
  void send_junk(const bt::Request& r, const bt::Endpoint& to) {
    std::uint8_t out[bt::kMaxDatagram];
    const bt::Reply good = bbtest::reply_of(r.seq, 1.0);
    const std::size_t n = bt::encode_reply(good, true, out);
    socket_->send_to(out, n - 1, to);   // short
    std::uint8_t big[bt::kMaxDatagram] = {};
    std::memcpy(big, out, n);
    socket_->send_to(big, n + 8, to);   // long
    out[0] ^= 0x5a;
    socket_->send_to(out, n, to);       // bad magic
    out[0] ^= 0x5a;
    out[4] = 9;
    socket_->send_to(out, n, to);       // bad version
    out[4] = bt::kVersion;
    out[6] = 1;
    socket_->send_to(out, n, to);       // bad kind
    out[6] = 3;
    bt::encode_reply(bbtest::reply_of(r.seq + 1000, 1.0), true, out);
    socket_->send_to(out, n, to);       // out of order (a seq not yet sent)
    if (has_last_) socket_->send_to(last_, n, to);  // duplicate of the previous reply
    bt::encode_reply(good, true, out);
    foreign_.send_to(out, n, to);      // right seq, wrong sender
  }

  void loop() {
    std::uint8_t in[bt::kMaxDatagram], out[bt::kMaxDatagram];
    std::int64_t k = 0;
    while (!stop_.load()) {
      std::size_t n = 0;
      bt::Endpoint from;
      if (socket_->receive(in, sizeof in, n, from, bt::Clock::now() + 5ms) != bt::UdpSocket::Status::Ok) continue;
      bt::Request r;
      if (bt::decode_request(in, n, framed_, bt::Shape{}, r) != bt::Decode::Ok || r.kind != bt::MessageKind::Step) continue;
      const Action a = script_(k++);
      if (a.junk) send_junk(r, from);
      if (!a.answer) continue;
      if (a.delay.count() > 0) std::this_thread::sleep_for(a.delay);
      const std::size_t m = bt::encode_reply(bbtest::reply_of(r.seq, a.force), framed_, out);
      socket_->send_to(out, m, from);
      if (a.duplicate) socket_->send_to(out, m, from);
      answered_.fetch_add(1);
      std::memcpy(last_, out, m);
      has_last_ = true;
      if (closed_.load()) {
        socket_.reset();
        return;
      }
    }
  }

  std::function<Action(std::int64_t)> script_;
  bool framed_;
  std::unique_ptr<bt::UdpSocket> socket_ = std::make_unique<bt::UdpSocket>();
  bt::Endpoint at_ = socket_->local();
  bt::UdpSocket foreign_;
  std::uint8_t last_[bt::kMaxDatagram] = {};
  bool has_last_ = false;
  std::atomic<bool> stop_{false};
  std::atomic<bool> closed_{false};
  std::atomic<std::int64_t> answered_{0};
  std::thread thread_;
};

double force_of(std::int64_t k) { return 0.5 + 0.001 * static_cast<double>(k); }
}  // namespace

TEST(ExternalController, PortsAndOptions) {
  bt::UdpSocket peer;
  bt::ExternalController ext(udp_to(peer.local(), true));
  ASSERT_EQ(ext.input_ports().size(), 4u);
  EXPECT_EQ(ext.input_ports()[2].name, "phi");
  EXPECT_TRUE(ext.input_ports()[2].direct_feedthrough);
  EXPECT_EQ(ext.output_ports()[0].name, "force");
  EXPECT_NE(ext.local_port(), 0);
  EXPECT_NE(ext.peer().find(peer.local().to_string()), std::string::npos) << ext.peer();

  bt::ExternalControllerOptions bad = udp_to(peer.local(), true);
  bad.timeout = 0.0;
  EXPECT_THROW(bt::ExternalController{bad}, bb::ParameterError);
  bad = udp_to(peer.local(), true);
  bad.remote = "somewhere:80";
  EXPECT_THROW(bt::ExternalController{bad}, bb::ParameterError);
  bad = bt::ExternalControllerOptions{};
  bad.transport = bt::TransportKind::Shm;
  bad.shm_name = "a/b";
  EXPECT_THROW(bt::ExternalController{bad}, bb::ParameterError);
  EXPECT_THROW(bt::parse_timeout_policy("retry", "x"), bb::ParameterError);
}

TEST(ExternalController, UdpFramedAndRawGiveTheInProcessPidTrajectoryBitForBit) {
  auto reference = in_process_pid();
  reference->engine->run_steps(kSteps);
  for (bool framed : {true, false}) {
    bt::UdpServer server(bt::Endpoint{}, framed);
    PidLaw pid;
    ServerThread<bt::UdpServer> serving(server, pid);
    auto loop = external(udp_to(server.local(), framed));
    const bb::RunResult r = loop->engine->run_steps(kSteps);
    EXPECT_EQ(r.kind, bb::StopKind::Completed);
    expect_same_bits(reference->engine->log(), loop->engine->log());
    const bt::TransportCounters& c = loop->external->counters();
    EXPECT_EQ(c.requests, static_cast<std::uint64_t>(kSteps));
    EXPECT_EQ(c.replies, c.requests);
    EXPECT_EQ(c.timeouts + c.late + c.duplicate + c.out_of_order + c.malformed() + c.foreign, 0u) << c.summary();
  }
}

TEST(ExternalController, SharedMemoryGivesTheInProcessPidTrajectoryBitForBit) {
  auto reference = in_process_pid();
  reference->engine->run_steps(kSteps);
  const std::string name = "/bb_test_block_" + std::to_string(::getpid());
  bt::ShmServer server(name);
  PidLaw pid;
  ServerThread<bt::ShmServer> serving(server, pid);
  bt::ExternalControllerOptions o;
  o.transport = bt::TransportKind::Shm;
  o.shm_name = name;
  o.timeout = 2.0;
  auto loop = external(o);
  for (int run = 0; run < 2; ++run) {  // a second run starts the controller afresh
    loop->engine->run_steps(kSteps);
    expect_same_bits(reference->engine->log(), loop->engine->log());
    EXPECT_EQ(loop->external->counters().replies, static_cast<std::uint64_t>(kSteps));
  }
  EXPECT_EQ(serving.join().runs, 2u);
}

TEST(ExternalController, TimeoutPolicies) {
  const std::set<std::int64_t> silent = {3, 4, 7};
  auto script = [&](std::int64_t k) {
    Action a;
    a.answer = silent.count(k) == 0;
    a.force = force_of(k);
    return a;
  };
  for (bt::TimeoutPolicy policy : {bt::TimeoutPolicy::Hold, bt::TimeoutPolicy::Zero}) {
    ScriptedPeer peer(script);
    bt::ExternalControllerOptions o = udp_to(peer.endpoint(), true);
    o.timeout = 0.02;
    o.on_timeout = policy;
    auto loop = external(o);
    ASSERT_EQ(loop->engine->run_steps(10).kind, bb::StopKind::Completed);
    const std::vector<double> f = loop->engine->log().column("force");
    for (std::int64_t k = 0; k < 10; ++k) {
      double expected = force_of(k);
      if (silent.count(k) != 0) expected = policy == bt::TimeoutPolicy::Zero ? 0.0 : (k == 4 ? force_of(2) : force_of(k - 1));
      EXPECT_EQ(f[static_cast<std::size_t>(k)], expected) << "step " << k << " policy " << bt::to_string(policy);
    }
    EXPECT_EQ(loop->external->counters().timeouts, 3u);
    EXPECT_EQ(loop->external->counters().replies, 7u);
  }
  ScriptedPeer peer(script);
  bt::ExternalControllerOptions o = udp_to(peer.endpoint(), true);
  o.timeout = 0.02;
  o.on_timeout = bt::TimeoutPolicy::Abort;
  auto loop = external(o);
  try {
    loop->engine->run_steps(10);
    FAIL() << "abort must end the run";
  } catch (const bb::BlockError& e) {
    EXPECT_EQ(e.block(), "ext");
    const std::string inner = nested_message(e);
    EXPECT_NE(inner.find("no reply within 20 ms"), std::string::npos) << inner;
    EXPECT_NE(inner.find(peer.endpoint().to_string()), std::string::npos) << inner;
    EXPECT_NE(inner.find("t = 0.003"), std::string::npos) << inner;
  }
  EXPECT_EQ(loop->engine->log().rows(), 3u) << "the log keeps the completed steps";
  EXPECT_EQ(loop->engine->last_result().kind, bb::StopKind::Error);
}

TEST(ExternalController, MaxMissedAbortsUnderHold) {
  ScriptedPeer peer([](std::int64_t k) {
    Action a;
    a.answer = k < 2;
    return a;
  });
  bt::ExternalControllerOptions o = udp_to(peer.endpoint(), true);
  o.timeout = 0.01;
  o.on_timeout = bt::TimeoutPolicy::Hold;
  o.max_missed = 3;
  auto loop = external(o);
  EXPECT_THROW(loop->engine->run_steps(100), bb::BlockError);
  EXPECT_EQ(loop->engine->log().rows(), 4u);
}

TEST(ExternalController, LateRepliesAreCountedAndDropped) {
  // The answer to step 2 comes 25 ms after its 50 ms timeout, while step 3
  // waits; step 3's own answer follows at once.
  ScriptedPeer peer([](std::int64_t k) {
    Action a;
    a.force = force_of(k);
    if (k == 2) a.delay = 75ms;
    return a;
  });
  bt::ExternalControllerOptions o = udp_to(peer.endpoint(), true);
  o.timeout = 0.05;
  o.on_timeout = bt::TimeoutPolicy::Hold;
  auto loop = external(o);
  loop->engine->run_steps(6);
  const std::vector<double> f = loop->engine->log().column("force");
  EXPECT_EQ(f[2], force_of(1));  // held
  EXPECT_EQ(f[3], force_of(3));  // the late answer to step 2 was not taken for step 3
  EXPECT_EQ(loop->external->counters().timeouts, 1u);
  EXPECT_EQ(loop->external->counters().late, 1u);
}

TEST(ExternalController, EveryBadDatagramIsCountedAndDropped) {
  auto script = [](std::int64_t k) {
    Action a;
    a.force = force_of(k);
    a.junk = true;
    return a;
  };
  ScriptedPeer peer(script);
  auto loop = external(udp_to(peer.endpoint(), true));
  constexpr std::int64_t n = 50;
  ASSERT_EQ(loop->engine->run_steps(n).kind, bb::StopKind::Completed);
  const std::vector<double> f = loop->engine->log().column("force");
  for (std::int64_t k = 0; k < n; ++k) ASSERT_EQ(f[static_cast<std::size_t>(k)], force_of(k));
  const bt::TransportCounters& c = loop->external->counters();
  EXPECT_EQ(c.replies, 50u);
  EXPECT_EQ(c.short_datagrams, 50u);
  EXPECT_EQ(c.long_datagrams, 50u);
  EXPECT_EQ(c.bad_magic, 50u);
  EXPECT_EQ(c.bad_version, 50u);
  EXPECT_EQ(c.bad_kind, 50u);
  EXPECT_EQ(c.out_of_order, 50u);
  EXPECT_EQ(c.duplicate, 49u);
  EXPECT_EQ(c.foreign, 50u);
  EXPECT_EQ(c.malformed(), 250u);
  EXPECT_EQ(c.timeouts, 0u);
}

TEST(ExternalController, NonFiniteReplyIsTheNonFiniteForceError) {
  ScriptedPeer peer([](std::int64_t k) {
    Action a;
    a.force = k == 5 ? std::nan("") : 1.0;
    return a;
  });
  auto loop = external(udp_to(peer.endpoint(), true));
  try {
    loop->engine->run_steps(20);
    FAIL();
  } catch (const bb::BlockError& e) {
    bool non_finite = false;
    try {
      std::rethrow_if_nested(e);
    } catch (const bb::NonFiniteSignalError& inner) {
      non_finite = true;
      EXPECT_NE(std::string(inner.what()).find("received force nan"), std::string::npos) << inner.what();
    } catch (...) {
    }
    EXPECT_TRUE(non_finite);
  }
  EXPECT_EQ(loop->engine->log().rows(), 5u);
  EXPECT_EQ(loop->external->counters().non_finite, 1u);
}

TEST(ExternalController, APeerThatDiesEndsTheRunUnderAbort) {
  ScriptedPeer* self = nullptr;
  ScriptedPeer peer([&self](std::int64_t k) {
    Action a;
    a.force = force_of(k);
    if (k == 5) self->die();  // after this answer, nothing listens
    return a;
  });
  self = &peer;
  bt::ExternalControllerOptions o = udp_to(peer.endpoint(), true);
  o.timeout = 5.0;  // the refusal comes long before this
  auto loop = external(o);
  const auto t0 = bt::Clock::now();
  try {
    loop->engine->run_steps(1000);
    FAIL();
  } catch (const bb::BlockError& e) {
    const std::string inner = nested_message(e);
    EXPECT_NE(inner.find("connection refused"), std::string::npos) << inner;
    EXPECT_NE(inner.find(peer.endpoint().to_string()), std::string::npos) << inner;
  }
  EXPECT_LT(bt::Clock::now() - t0, 2s);
  EXPECT_EQ(loop->engine->log().rows(), 6u);
  EXPECT_EQ(loop->external->counters().refused, 1u);
}

TEST(ExternalController, WaitsForAControllerThatStartsLate) {
  bt::Endpoint at;
  {
    bt::UdpSocket probe;
    at = probe.local();
  }
  bt::ExternalControllerOptions o = udp_to(at, true);
  o.startup_timeout = 5.0;
  auto loop = external(o);
  PidLaw pid;
  std::unique_ptr<bt::UdpServer> server;
  std::thread late([&] {
    std::this_thread::sleep_for(100ms);
    server = std::make_unique<bt::UdpServer>(at, true);
    bt::ServeLimits limits;
    limits.idle_timeout = 2.0;
    server->serve(pid, limits);
  });
  const bb::RunResult r = loop->engine->run_steps(100);
  late.join();
  EXPECT_EQ(r.kind, bb::StopKind::Completed);
  EXPECT_EQ(loop->external->counters().replies, 100u);
}

TEST(ExternalController, SharedMemoryControllerThatGoesAway) {
  const std::string name = "/bb_test_gone_" + std::to_string(::getpid());
  bt::ExternalControllerOptions o;
  o.transport = bt::TransportKind::Shm;
  o.shm_name = name;
  o.timeout = 5.0;
  o.startup_timeout = 0.05;
  {
    auto loop = external(o);
    try {
      loop->engine->run_steps(10);
      FAIL();
    } catch (const bb::BlockError& e) {
      EXPECT_EQ(e.callback(), "initialize");
      EXPECT_NE(nested_message(e).find("start it first"), std::string::npos) << nested_message(e);
    }
  }
  std::atomic<bool> up{false};
  std::thread controller([&] {
    bt::ShmServer server(name);
    up.store(true);
    PidLaw pid;
    bt::ServeLimits limits;
    limits.max_requests = 5;
    server.serve(pid, limits);
  });  // answers 5 requests, then closes and unlinks the segment
  while (!up.load()) std::this_thread::sleep_for(1ms);
  auto loop = external(o);
  const auto t0 = bt::Clock::now();
  try {
    loop->engine->run_steps(100);
    FAIL();
  } catch (const bb::BlockError& e) {
    EXPECT_NE(nested_message(e).find("the controller is gone"), std::string::npos) << nested_message(e);
  }
  controller.join();
  EXPECT_LT(bt::Clock::now() - t0, 2s) << "noticed at once, not at the 5 s timeout";
  EXPECT_EQ(loop->engine->log().rows(), 5u);
  EXPECT_EQ(loop->external->counters().refused, 1u);
}

// -- hardening ---------------------------------------------------------------

namespace {
// Fed the external controller's force (direct feedthrough, so it runs right
// after it in the same step): holds the step until the peer has sent every
// copy of this step's answer, so a duplicate is queued before the next
// request goes out, whatever the scheduler does.
class WaitForPeer : public bb::Block {
 public:
  explicit WaitForPeer(const ScriptedPeer& peer) : bb::Block("wait_for_peer"), peer_(peer) {
    declare_input("u", 1, /*direct_feedthrough=*/true);
  }
  void outputs(bb::Context& ctx, const bb::Inputs& /*u*/, const bb::Outputs& /*y*/) override {
    const auto give_up = bt::Clock::now() + 5s;
    while (peer_.answered() < ctx.step() + 1 && bt::Clock::now() < give_up) std::this_thread::yield();
  }

 private:
  const ScriptedPeer& peer_;
};
}  // namespace

TEST(ExternalController, RawDuplicatesAreDrainedAndCountedAsUnmatched) {
  // Raw replies carry no seq: a copy queued before the next request is
  // drained and counted as unmatched (it is not claimed to be a duplicate or
  // a late reply: raw cannot tell); the run uses only the real answers.
  ScriptedPeer peer(
      [](std::int64_t k) {
        Action a;
        a.force = force_of(k);
        a.duplicate = true;
        return a;
      },
      /*framed=*/false);
  auto loop = std::make_unique<Loop>();
  loop->plant = &loop->d.emplace<bb::CartPole>(plant_options());
  loop->external = &loop->d.emplace<bt::ExternalController>(udp_to(peer.endpoint(), false), "ext");
  for (const char* s : {"x", "x_dot", "phi", "phi_dot"}) loop->d.connect(*loop->plant, s, *loop->external, s);
  auto& wait = loop->d.emplace<WaitForPeer>(peer);
  loop->d.connect(*loop->external, "force", wait, "u");
  finish(*loop, *loop->external, "force");
  constexpr std::int64_t n = 200;
  ASSERT_EQ(loop->engine->run_steps(n).kind, bb::StopKind::Completed);
  const std::vector<double> f = loop->engine->log().column("force");
  for (std::int64_t k = 0; k < n; ++k) ASSERT_EQ(f[static_cast<std::size_t>(k)], force_of(k)) << "step " << k;
  const bt::TransportCounters& c = loop->external->counters();
  EXPECT_EQ(c.replies, static_cast<std::uint64_t>(n));
  EXPECT_EQ(c.unmatched, static_cast<std::uint64_t>(n - 1)) << c.summary();  // the last copy is never drained
  EXPECT_EQ(c.late + c.duplicate + c.timeouts, 0u) << c.summary();
}

TEST(ExternalController, AnInterruptEndsAWaitOnTheUdpPeerAsInterrupted) {
  bb::clear_interrupt();
  ScriptedPeer peer([](std::int64_t k) {
    Action a;
    a.answer = k < 20;  // then silent: the block waits for step 20's answer
    a.force = force_of(k);
    return a;
  });
  bt::ExternalControllerOptions o = udp_to(peer.endpoint(), true);
  o.timeout = 30.0;
  auto loop = external(o);
  std::atomic<bool> raised{false};
  bt::Clock::time_point raised_at{};
  std::thread ctrl_c([&] {
    while (peer.answered() < 20) std::this_thread::sleep_for(1ms);
    std::this_thread::sleep_for(100ms);  // well inside the wait for step 20
    raised_at = bt::Clock::now();
    raised.store(true);
    bb::request_interrupt();  // what a SIGINT handler does, from another thread (no EINTR here)
  });
  const bb::RunResult r = loop->engine->run_steps(1000);
  const auto ended = bt::Clock::now();
  ctrl_c.join();
  bb::clear_interrupt();
  ASSERT_TRUE(raised.load());
  EXPECT_EQ(r.kind, bb::StopKind::Interrupted);
  EXPECT_EQ(r.steps, 20);  // step 20 did not complete
  EXPECT_EQ(loop->engine->log().rows(), 20u);
  EXPECT_LT(ended - raised_at, 500ms) << "seen within a poll slice, not at the 30 s timeout";
}

TEST(ExternalController, AnInterruptEndsAWaitOnTheShmPeerAsInterrupted) {
  bb::clear_interrupt();
  const std::string name = "/bb_test_interrupt_" + std::to_string(::getpid());
  bt::ShmControllerEnd controller(name);  // made, never answers
  bt::ExternalControllerOptions o;
  o.transport = bt::TransportKind::Shm;
  o.shm_name = name;
  o.timeout = 30.0;
  auto loop = external(o);
  bt::Clock::time_point raised_at{};
  std::thread ctrl_c([&] {
    std::this_thread::sleep_for(200ms);
    raised_at = bt::Clock::now();
    bb::request_interrupt();
  });
  const bb::RunResult r = loop->engine->run_steps(1000);
  const auto ended = bt::Clock::now();
  ctrl_c.join();
  bb::clear_interrupt();
  EXPECT_EQ(r.kind, bb::StopKind::Interrupted);
  EXPECT_EQ(r.steps, 0);
  EXPECT_LT(ended - raised_at, 500ms);
}

namespace {
// PidLaw at its own sample period (a 100 Hz controller).
struct PidAt100Hz : PidLaw {
  double sample_period() const override { return 0.01; }
};
}  // namespace

TEST(ExternalController, AdoptsTheControllersSampleTimeOrRefusesAMismatch) {
  // The in-process reference: the same PID as a 100 Hz block. At 100 Hz it
  // loses the pendulum after the default 0.5 N*s kick, so a smaller one.
  const bb::CartPoleOptions plant = plant_options(0.2);
  auto reference = std::make_unique<Loop>();
  reference->plant = &reference->d.emplace<bb::CartPole>(plant);
  bb::blocks::PidOptions po;
  po.kp = 100;
  po.ki = 20;
  po.kd = 20;
  po.n = 80;
  po.u_min = -30;
  po.u_max = 30;
  po.measurement_port = "phi";
  po.output_port = "force";
  po.sample_period = 0.01;
  auto& pid = reference->d.emplace<bb::blocks::Pid>(po);
  reference->d.connect(*reference->plant, "phi", pid, "phi");
  finish(*reference, pid, "force");
  ASSERT_EQ(reference->engine->run_steps(kSteps).kind, bb::StopKind::Completed);

  bt::UdpServer server(bt::Endpoint{}, true);
  PidAt100Hz controller;
  ServerThread<bt::UdpServer> serving(server, controller);
  auto loop = external(udp_to(server.local(), true), plant);  // no sample_period: adopt the controller's
  ASSERT_EQ(loop->engine->run_steps(kSteps).kind, bb::StopKind::Completed);
  expect_same_bits(reference->engine->log(), loop->engine->log());
  EXPECT_EQ(loop->external->run_period(), 0.01);
  EXPECT_EQ(loop->external->counters().requests, 201u);  // 0, 10, ..., 2000 ms

  bt::ExternalControllerOptions o = udp_to(server.local(), true);
  o.sample_period = 0.002;
  auto mismatched = external(o);
  try {
    mismatched->engine->run_steps(10);
    FAIL() << "a mismatched sample time must end the run";
  } catch (const bb::BlockError& e) {
    const std::string inner = nested_message(e);
    EXPECT_NE(inner.find("the controller runs at sample time 0.01 s, this block at 0.002 s"), std::string::npos)
        << inner;
  }
}

TEST(UdpServer, AFirstHitFromAnotherAddressDoesNotTakeOverALiveRun) {
  bt::UdpServer server(bt::Endpoint{}, true);
  PidLaw pid;
  ServerThread<bt::UdpServer> serving(server, pid);
  bt::UdpSocket plant, forger;
  std::uint8_t buf[bt::kMaxDatagram];
  auto ask = [&](bt::UdpSocket& from, std::uint64_t seq, bool first, bt::Reply& reply) {
    bt::Request r;
    r.flags = first ? bt::kFlagFirstHit : 0;
    r.seq = seq;
    r.period = r.dt = 1e-3;
    r.sensors = {0.0, 0.0, 0.1, 0.0};
    from.send_to(buf, bt::encode_request(r, true, buf), server.local());
    std::uint8_t in[bt::kMaxDatagram];
    std::size_t n = 0;
    bt::Endpoint sender;
    if (from.receive(in, sizeof in, n, sender, bt::Clock::now() + 200ms) != bt::UdpSocket::Status::Ok) return false;
    return bt::decode_reply(in, n, true, bt::Shape{}, reply) == bt::Decode::Ok;
  };
  bt::Reply reply;
  ASSERT_TRUE(ask(plant, 1, true, reply));
  EXPECT_FALSE(ask(forger, 7, true, reply)) << "the forger got an answer";
  ASSERT_TRUE(ask(plant, 2, false, reply)) << "the real plant was dropped";
  EXPECT_EQ(reply.seq, 2u);
  const bt::ServeStats& stats = serving.join();
  EXPECT_EQ(stats.runs, 1u);
  EXPECT_EQ(stats.requests, 2u);
  EXPECT_EQ(stats.dropped.foreign, 1u);
}

TEST(TransportDeadline, SaturatesInsteadOfOverflowing) {
  const bt::Clock::time_point now = bt::Clock::now();
  EXPECT_EQ(bt::deadline_after(now, 1.5) - now, std::chrono::milliseconds(1500));
  EXPECT_EQ(bt::deadline_after(now, 1e10), bt::Clock::time_point::max());  // 1e13 ms: ~317 years
  EXPECT_EQ(bt::deadline_after(now, HUGE_VAL), bt::Clock::time_point::max());
  EXPECT_GT(bt::deadline_after(now, 1e9), now + std::chrono::hours(24 * 365 * 31));
}

// -- any counts of values -------------------------------------------------------
namespace {
// Two sensors in (phi, phi_dot), two actuators out: a PD force, and a
// second value that mixes in the step time (so t travels right too).
struct TwoByTwo : bt::Controller {
  void compute(const bt::Request& r, double* out) override {
    out[0] = -(40.0 * r.sensors[0] + 3.0 * r.sensors[1]);
    out[1] = 0.5 * r.sensors[0] - r.t;
  }
};

// The same law as a block in the diagram: the in-process reference.
class InProcessLaw : public bb::Block {
 public:
  InProcessLaw(bt::Controller& law, const bt::Shape& shape) : bb::Block("law"), law_(law), shape_(shape) {
    for (const char* s : {"phi", "phi_dot"}) declare_input(s, 1, true);
    for (const char* a : {"force", "aux"}) declare_output(a, 1);
  }
  void outputs(bb::Context& ctx, const bb::Inputs& u, const bb::Outputs& y) override {
    bt::Request r;
    r.t = ctx.time();
    r.step = ctx.step();
    r.shape = shape_;
    for (std::size_t i = 0; i < shape_.sensors; ++i) r.sensors[i] = u[i][0];
    double out[2];
    law_.compute(r, out);
    for (std::size_t i = 0; i < shape_.actuators; ++i) y[i][0] = out[i];
  }

 private:
  bt::Controller& law_;
  bt::Shape shape_;
};

const bt::Shape kTwoByTwo{2, 2};

bt::ExternalControllerOptions two_by_two(bt::ExternalControllerOptions o) {
  o.sensors = {"phi", "phi_dot"};
  o.actuators = {"force", "aux"};
  return o;
}

// The plant, the controller block `ctrl` (sensors phi, phi_dot; actuators force, aux), logs.
std::unique_ptr<Loop> two_by_two_loop(const std::function<bb::Block&(bb::Diagram&)>& make) {
  auto loop = std::make_unique<Loop>();
  loop->plant = &loop->d.emplace<bb::CartPole>(plant_options());
  bb::Block& ctrl = make(loop->d);
  for (const char* s : {"phi", "phi_dot"}) loop->d.connect(*loop->plant, s, ctrl, s);
  finish(*loop, ctrl, "force");
  loop->engine->log_output(ctrl, "aux", "aux");
  return loop;
}

std::string run_error(Loop& loop, std::int64_t steps) {
  try {
    loop.engine->run_steps(steps);
  } catch (const bb::BlockError& e) {
    return nested_message(e);
  }
  return "(no error)";
}
}  // namespace

TEST(ExternalController, PortNamesAndCountsFollowTheOptions) {
  bt::UdpSocket peer;
  bt::ExternalControllerOptions o = udp_to(peer.local(), true);
  o.sensors = {"theta", "alpha", "theta_dot", "alpha_dot"};
  o.actuators = {"voltage"};
  bt::ExternalController furuta(o);
  ASSERT_EQ(furuta.input_ports().size(), 4u);
  EXPECT_EQ(furuta.input_ports()[1].name, "alpha");
  ASSERT_EQ(furuta.output_ports().size(), 1u);
  EXPECT_EQ(furuta.output_ports()[0].name, "voltage");
  EXPECT_EQ(furuta.shape(), (bt::Shape{4, 1}));
  bt::ExternalController wide(two_by_two(udp_to(peer.local(), false)));
  EXPECT_EQ(wide.shape(), kTwoByTwo);
  EXPECT_EQ(wide.output_ports()[1].name, "aux");

  auto refused = [&](std::vector<std::string> sensors, std::vector<std::string> actuators) {
    bt::ExternalControllerOptions bad = udp_to(peer.local(), true);
    bad.sensors = std::move(sensors);
    bad.actuators = std::move(actuators);
    try {
      bt::ExternalController{bad};
    } catch (const bb::ParameterError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(refused({}, {"u"}).find("sensors"), std::string::npos);
  EXPECT_NE(refused({"a", "a"}, {"u"}).find("'a' is given twice"), std::string::npos);
  EXPECT_NE(refused({"a"}, {""}).find("actuators"), std::string::npos);
  EXPECT_NE(refused(std::vector<std::string>(65, "s"), {"u"}).find("1 to 64"), std::string::npos);
}

TEST(ExternalController, TwoSensorsTwoActuatorsOverEachTransportAreBitIdenticalToInProcess) {
  TwoByTwo law;
  auto reference = two_by_two_loop([&](bb::Diagram& d) -> bb::Block& { return d.emplace<InProcessLaw>(law, kTwoByTwo); });
  ASSERT_EQ(reference->engine->run_steps(kSteps).kind, bb::StopKind::Completed);
  const std::vector<double> aux = reference->engine->log().column("aux");
  ASSERT_NE(aux[100], aux[200]);  // the second value moves

  for (bool framed : {true, false}) {
    bt::UdpServer server(bt::Endpoint{}, framed, kTwoByTwo);
    ServerThread<bt::UdpServer> serving(server, law);
    bt::ExternalController* ext = nullptr;
    auto loop = two_by_two_loop([&](bb::Diagram& d) -> bb::Block& {
      ext = &d.emplace<bt::ExternalController>(two_by_two(udp_to(server.local(), framed)), "ext");
      return *ext;
    });
    ASSERT_EQ(loop->engine->run_steps(kSteps).kind, bb::StopKind::Completed);
    expect_same_bits(reference->engine->log(), loop->engine->log());
    EXPECT_EQ(ext->counters().replies, static_cast<std::uint64_t>(kSteps)) << ext->counters().summary();
  }
  const std::string name = "/bb_test_2x2_" + std::to_string(::getpid());
  bt::ShmServer server(name, kTwoByTwo);
  ServerThread<bt::ShmServer> serving(server, law);
  auto loop = two_by_two_loop([&](bb::Diagram& d) -> bb::Block& {
    bt::ExternalControllerOptions o;
    o.transport = bt::TransportKind::Shm;
    o.shm_name = name;
    o.timeout = 2.0;
    return d.emplace<bt::ExternalController>(two_by_two(o), "ext");
  });
  ASSERT_EQ(loop->engine->run_steps(kSteps).kind, bb::StopKind::Completed);
  expect_same_bits(reference->engine->log(), loop->engine->log());
}

TEST(ExternalController, AControllerOfOtherCountsIsAnErrorNamingBoth) {
  TwoByTwo law;
  const std::string both =
      "2 sensor values and 2 actuator values; this block sends and expects 4 sensor values and 1 actuator value";
  {  // framed UDP: the server answers with its own counts; the plant fails at once
    bt::UdpServer server(bt::Endpoint{}, true, kTwoByTwo);
    ServerThread<bt::UdpServer> serving(server, law);
    auto loop = external(udp_to(server.local(), true));
    const std::string message = run_error(*loop, 10);
    // At once, on the server's answer: not at the timeout.
    EXPECT_EQ(loop->external->counters().bad_counts, 1u);
    EXPECT_EQ(loop->external->counters().timeouts, 0u);
    EXPECT_NE(message.find("the controller exchanges " + both), std::string::npos) << message;
    EXPECT_NE(message.find(server.local().to_string()), std::string::npos) << message;
    EXPECT_EQ(serving.join().dropped.bad_counts, 1u);
    EXPECT_EQ(serving.join().runs, 0u) << "no run starts for a plant of other counts";
  }
  {  // shared memory: the plant refuses the segment
    const std::string name = "/bb_test_counts_" + std::to_string(::getpid());
    bt::ShmServer server(name, kTwoByTwo);
    bt::ExternalControllerOptions o;
    o.transport = bt::TransportKind::Shm;
    o.shm_name = name;
    auto loop = external(o);
    const std::string message = run_error(*loop, 10);
    EXPECT_NE(message.find("the controller made the segment for " + both), std::string::npos) << message;
  }
  {  // raw UDP carries no counts: replies of the wrong size, and the timeout says so
    bt::UdpServer server(bt::Endpoint{}, false, bt::Shape{4, 2});
    ServerThread<bt::UdpServer> serving(server, law);
    bt::ExternalControllerOptions o = udp_to(server.local(), false);
    o.timeout = o.startup_timeout = 0.2;
    auto loop = external(o);
    const std::string message = run_error(*loop, 10);
    EXPECT_NE(message.find("no reply within 200 ms (its replies were 16 bytes; raw replies carry 8 bytes per "
                           "actuator value and this block expects 1 (8 bytes)"),
              std::string::npos)
        << message;
  }
}

TEST(ExternalController, APeerOfAnotherVersionIsNamedWithBothVersions) {
  {  // a framed peer of version 2 (16-byte header, one force)
    bt::UdpSocket peer;
    std::atomic<bool> stop{false};
    std::thread answering([&] {
      std::uint8_t in[bt::kMaxDatagram];
      while (!stop.load()) {
        std::size_t n = 0;
        bt::Endpoint from;
        if (peer.receive(in, sizeof in, n, from, bt::Clock::now() + 5ms) != bt::UdpSocket::Status::Ok) continue;
        std::uint8_t v2[32] = {'B', 'B', 'X', '1', 2, 0, 3, 0};
        std::memcpy(v2 + 8, in + 8, 8);  // its seq
        peer.send_to(v2, sizeof v2, from);
      }
    });
    bt::ExternalControllerOptions o = udp_to(peer.local(), true);
    o.timeout = o.startup_timeout = 0.1;
    auto loop = external(o);
    const std::string message = run_error(*loop, 10);
    stop.store(true);
    answering.join();
    EXPECT_NE(message.find("the peer answers in protocol version 2, this block speaks version 3: update "
                           "blockbridge at both ends"),
              std::string::npos)
        << message;
  }
  {  // a shared-memory segment of version 2 (256 bytes)
    const std::string name = "/bb_test_v2_" + std::to_string(::getpid());
    const int fd = ::shm_open(name.c_str(), O_CREAT | O_EXCL | O_RDWR, 0600);
    ASSERT_GE(fd, 0);
    const std::uint32_t head[5] = {bt::kShmMagic, 2, 256, bt::kShmReady, static_cast<std::uint32_t>(::getpid())};
    ASSERT_EQ(::ftruncate(fd, 256), 0);
    ASSERT_EQ(::pwrite(fd, head, sizeof head, 0), static_cast<ssize_t>(sizeof head));
    ::close(fd);
    bt::ExternalControllerOptions o;
    o.transport = bt::TransportKind::Shm;
    o.shm_name = name;
    auto loop = external(o);
    const std::string message = run_error(*loop, 10);
    ::shm_unlink(name.c_str());
    EXPECT_NE(message.find("is a blockbridge segment of version 2; this end speaks version 3: update blockbridge "
                           "at both ends"),
              std::string::npos)
        << message;
  }
}
