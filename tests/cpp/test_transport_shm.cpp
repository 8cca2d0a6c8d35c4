// The shared-memory channel: names, handshake across threads and across a
// fork, a controller that dies, leftovers, cleanup.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <fcntl.h>
#include <thread>

#include "bb/block_api/parameter_error.hpp"
#include "bb/transport/errors.hpp"
#include "bb/transport/server.hpp"
#include "bb/transport/shm_channel.hpp"
#include "transport_peers.hpp"

namespace bt = bb::transport;
using namespace std::chrono_literals;

namespace {
std::string unique_name(const char* what) {
  static int counter = 0;
  return "/bb_test_" + std::string(what) + "_" + std::to_string(::getpid()) + "_" + std::to_string(++counter);
}

bool exists(const std::string& name) {
  const int fd = ::shm_open(name.c_str(), O_RDONLY, 0);
  if (fd >= 0) ::close(fd);
  return fd >= 0;
}

// Unlinks on scope exit, whatever happened.
struct Unlink {
  std::string name;
  ~Unlink() { ::shm_unlink(name.c_str()); }
};

struct Tripler : bt::Controller {
  void compute(const bt::Request& r, double* out) override { out[0] = 3.0 * r.sensors[2] + static_cast<double>(r.step); }
};

std::unique_ptr<bt::ShmPlantEnd> attach(const std::string& name, std::chrono::milliseconds within) {
  const auto deadline = bt::Clock::now() + within;
  while (bt::Clock::now() < deadline) {
    if (auto seg = bt::ShmSegment::open_if_exists(name)) {
      if (seg->layout().state.load() == bt::kShmReady) return std::make_unique<bt::ShmPlantEnd>(std::move(*seg));
    }
    std::this_thread::sleep_for(1ms);
  }
  return nullptr;
}

void exchange_many(bt::ShmPlantEnd& plant, int count) {
  bt::TransportCounters c;
  for (int i = 0; i < count; ++i) {
    bt::Request r;
    r.step = i;
    r.flags = i == 0 ? bt::kFlagFirstHit : 0;
    r.sensors[2] = 0.25 * i;
    const std::uint32_t n = plant.post(r);
    bt::Reply rep;
    ASSERT_EQ(plant.wait_reply(n, bt::Clock::now() + 5s, 20000, rep, c), bt::ShmPlantEnd::Wait::Reply);
    ASSERT_EQ(rep.actuators[0], 0.75 * i + i);
  }
  EXPECT_EQ(c.late, 0u);
}
}  // namespace

TEST(TransportShm, Names) {
  EXPECT_EQ(bt::shm_name("bb_ctrl", "t", "shm"), "/bb_ctrl");
  EXPECT_EQ(bt::shm_name("/bb.ctrl-1", "t", "shm"), "/bb.ctrl-1");
  for (const char* bad : {"", "/", "a/b", "..", "with space", "//x"}) {
    EXPECT_THROW(bt::shm_name(bad, "t", "shm"), bb::ParameterError) << bad;
  }
}

TEST(TransportShm, HandshakeAcrossThreadsAndCleanup) {
  const std::string name = unique_name("threads");
  Unlink guard{name};
  bt::ServeStats stats;
  {
    bt::ShmServer server(name);
    EXPECT_TRUE(exists(name));
    Tripler tripler;
    std::thread t([&] { stats = server.serve(tripler, bt::ServeLimits{}); });
    {
      auto plant = attach(name, 2000ms);
      ASSERT_TRUE(plant);
      exchange_many(*plant, 2000);
      bt::Request bye;
      bye.kind = bt::MessageKind::Bye;
      plant->post(bye);
    }
    t.join();
  }
  EXPECT_EQ(stats.requests, 2000u);
  EXPECT_EQ(stats.end, bt::ServeEnd::Bye);
  EXPECT_FALSE(exists(name)) << "the controller unlinks its segment";
}

TEST(TransportShm, ReplyTimesOutWithoutAController) {
  const std::string name = unique_name("silent");
  Unlink guard{name};
  bt::ShmControllerEnd controller(name);  // never answers
  auto plant = attach(name, 1000ms);
  ASSERT_TRUE(plant);
  bt::TransportCounters c;
  const std::uint32_t n = plant->post(bt::Request{});
  bt::Reply rep;
  const auto t0 = bt::Clock::now();
  EXPECT_EQ(plant->wait_reply(n, t0 + 30ms, 1000, rep, c), bt::ShmPlantEnd::Wait::Timeout);
  EXPECT_GE(bt::Clock::now() - t0, 30ms);
  // The controller answers late: the plant, waiting for the next, counts it.
  bt::Request got;
  std::uint32_t m = 0;
  ASSERT_EQ(controller.wait_request(bt::Clock::now() + 1s, 0, got, m), bt::ShmControllerEnd::Wait::Request);
  const std::uint32_t n2 = plant->post(bt::Request{});
  controller.reply(m, bbtest::reply_of(0, 1.0));
  EXPECT_EQ(plant->wait_reply(n2, bt::Clock::now() + 30ms, 1000, rep, c), bt::ShmPlantEnd::Wait::Timeout);
  EXPECT_EQ(c.late, 1u);
}

TEST(TransportShm, ForkedControllerAndItsDeath) {
  const std::string name = unique_name("fork");
  Unlink guard{name};
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      bt::ShmServer server(name);
      Tripler tripler;
      bt::ServeLimits limits;
      limits.idle_timeout = 20.0;
      server.serve(tripler, limits);
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(0);
  }
  auto plant = attach(name, 5000ms);
  ASSERT_TRUE(plant) << "the forked controller did not create " << name;
  exchange_many(*plant, 1000);
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  bt::TransportCounters c;
  const std::uint32_t n = plant->post(bt::Request{});
  bt::Reply rep;
  const auto t0 = bt::Clock::now();
  EXPECT_EQ(plant->wait_reply(n, t0 + 10s, 1000, rep, c), bt::ShmPlantEnd::Wait::ControllerGone);
  EXPECT_LT(bt::Clock::now() - t0, 1s) << "a dead controller is noticed between sleep slices, not at the timeout";
  // Its segment is left behind; a new controller replaces it.
  EXPECT_TRUE(exists(name));
  plant.reset();
  bt::ShmServer again(name);
  EXPECT_EQ(again.name(), name);
}

TEST(TransportShm, ALiveControllerIsNotReplaced) {
  const std::string name = unique_name("busy");
  Unlink guard{name};
  bt::ShmControllerEnd first(name);
  EXPECT_THROW(bt::ShmControllerEnd{name}, bt::TransportError);
  auto plant = attach(name, 1000ms);
  ASSERT_TRUE(plant);
  plant->segment().layout().plant_pid.store(static_cast<std::int32_t>(::getppid()));  // "another live plant"
  EXPECT_THROW(bt::ShmPlantEnd(bt::ShmSegment::open(name)), bt::TransportError) << "one plant at a time";
}

TEST(TransportShm, ForeignSegmentIsRefused) {
  const std::string name = unique_name("foreign");
  Unlink guard{name};
  const int fd = ::shm_open(name.c_str(), O_CREAT | O_RDWR, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::ftruncate(fd, 4096), 0);
  ::close(fd);
  EXPECT_THROW(bt::ShmSegment::open(name), bt::TransportError);
  EXPECT_THROW(bt::ShmControllerEnd{name}, bt::TransportError);
  EXPECT_TRUE(exists(name)) << "never unlink what is not ours";
}
