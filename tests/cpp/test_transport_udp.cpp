// The UDP socket wrapper and the endpoint parser: loopback only.
#include <gtest/gtest.h>

#include <thread>

#include "bb/block_api/parameter_error.hpp"
#include "bb/transport/codec.hpp"
#include "bb/transport/endpoint.hpp"
#include "bb/transport/errors.hpp"
#include "bb/transport/server.hpp"
#include "bb/transport/udp_socket.hpp"

namespace bt = bb::transport;
using namespace std::chrono_literals;

TEST(TransportEndpoint, ParsesAndRejects) {
  const bt::Endpoint e = bt::parse_endpoint("127.0.0.1:9000", "t", "remote");
  EXPECT_EQ(e.address, 0x7f000001u);
  EXPECT_EQ(e.port, 9000);
  EXPECT_EQ(e.to_string(), "127.0.0.1:9000");
  EXPECT_EQ(bt::parse_endpoint("localhost:1", "t", "remote").address, 0x7f000001u);
  EXPECT_EQ(bt::parse_endpoint("127.0.0.1:0", "t", "local", true).port, 0);
  for (const char* bad : {"127.0.0.1", "127.0.0.1:", ":9000", "127.0.0.1:x", "127.0.0.1:70000", "127.0.0.1:0",
                          "example.com:9000", "127.0.0.1:9000x"}) {
    EXPECT_THROW(bt::parse_endpoint(bad, "t", "remote"), bb::ParameterError) << bad;
  }
  try {
    bt::parse_endpoint("nohost:1", "external controller 'ext'", "remote");
    FAIL();
  } catch (const bb::ParameterError& err) {
    EXPECT_NE(std::string(err.what()).find("remote"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("ext"), std::string::npos) << err.what();
  }
}

TEST(TransportUdp, BindsAnEphemeralLoopbackPort) {
  bt::UdpSocket s;
  EXPECT_EQ(s.local().address, 0x7f000001u);
  EXPECT_NE(s.local().port, 0);
  bt::UdpSocket other;
  EXPECT_NE(other.local().port, s.local().port);
  EXPECT_THROW(bt::UdpSocket{s.local()}, bt::TransportError);  // in use
}

TEST(TransportUdp, EchoInAThread) {
  bt::UdpSocket server;
  const bt::Endpoint at = server.local();
  std::thread echo([&server] {
    std::uint8_t buf[bt::kMaxDatagram];
    for (int i = 0; i < 100; ++i) {
      std::size_t n = 0;
      bt::Endpoint from;
      if (server.receive(buf, sizeof buf, n, from, bt::Clock::now() + 5s) != bt::UdpSocket::Status::Ok) return;
      server.send_to(buf, n, from);
    }
  });
  bt::UdpSocket client;
  for (int i = 0; i < 100; ++i) {
    const double v = 0.5 * i;
    ASSERT_EQ(client.send_to(&v, sizeof v, at), bt::UdpSocket::Status::Ok);
    double back = -1;
    std::size_t n = 0;
    bt::Endpoint from;
    ASSERT_EQ(client.receive(reinterpret_cast<std::uint8_t*>(&back), sizeof back, n, from, bt::Clock::now() + 5s),
              bt::UdpSocket::Status::Ok);
    EXPECT_EQ(n, sizeof v);
    EXPECT_EQ(back, v);
    EXPECT_EQ(from, at);
  }
  echo.join();
}

TEST(TransportUdp, ReceiveTimesOutAtTheDeadline) {
  bt::UdpSocket s;
  std::uint8_t buf[16];
  std::size_t n = 0;
  bt::Endpoint from;
  const auto t0 = bt::Clock::now();
  EXPECT_EQ(s.receive(buf, sizeof buf, n, from, t0 + 30ms), bt::UdpSocket::Status::Timeout);
  const auto waited = bt::Clock::now() - t0;
  EXPECT_GE(waited, 30ms);
  EXPECT_LT(waited, 1s);
}

TEST(TransportUdp, ALongDatagramReportsItsFullSize) {
  bt::UdpSocket a, b;
  std::uint8_t big[200] = {};
  a.send_to(big, sizeof big, b.local());
  std::uint8_t buf[bt::kMaxDatagram];
  std::size_t n = 0;
  bt::Endpoint from;
  ASSERT_EQ(b.receive(buf, sizeof buf, n, from, bt::Clock::now() + 5s), bt::UdpSocket::Status::Ok);
  EXPECT_EQ(n, 200u);
}

TEST(TransportUdp, NothingListeningIsRefused) {
  bt::Endpoint gone;
  {
    bt::UdpSocket closed;
    gone = closed.local();
  }
  bt::UdpSocket s;
  const double v = 1.0;
  s.send_to(&v, sizeof v, gone);
  std::uint8_t buf[16];
  std::size_t n = 0;
  bt::Endpoint from;
  EXPECT_EQ(s.receive(buf, sizeof buf, n, from, bt::Clock::now() + 2s), bt::UdpSocket::Status::Refused);
}

namespace {
struct Doubler : bt::Controller {
  int starts = 0, stops = 0;
  void start(const bt::Request&) override { ++starts; }
  void compute(const bt::Request& r, double* out) override { out[0] = 2.0 * r.sensors[2]; }
  void stop() override { ++stops; }
};
}  // namespace

TEST(TransportUdp, ServerAnswersFramedRequestsAndARepeatOnce) {
  bt::UdpServer server(bt::Endpoint{}, true);
  Doubler doubler;
  bt::ServeStats stats;
  std::thread t([&] { stats = server.serve(doubler, bt::ServeLimits{}); });
  bt::UdpSocket plant;
  std::uint8_t out[bt::kMaxDatagram], in[bt::kMaxDatagram];
  auto ask = [&](std::uint64_t seq, double phi, bool first) {
    bt::Request r;
    r.seq = seq;
    r.flags = first ? bt::kFlagFirstHit : 0;
    r.sensors[2] = phi;
    plant.send_to(out, bt::encode_request(r, true, out), server.local());
    std::size_t n = 0;
    bt::Endpoint from;
    EXPECT_EQ(plant.receive(in, sizeof in, n, from, bt::Clock::now() + 5s), bt::UdpSocket::Status::Ok);
    bt::Reply rep;
    EXPECT_EQ(bt::decode_reply(in, n, true, bt::Shape{}, rep), bt::Decode::Ok);
    EXPECT_EQ(rep.seq, seq);
    return rep.actuators[0];
  };
  EXPECT_EQ(ask(10, 1.5, true), 3.0);
  EXPECT_EQ(ask(11, 2.0, false), 4.0);
  EXPECT_EQ(ask(11, 2.0, false), 4.0);  // resent from the last reply
  const std::uint8_t junk[3] = {1, 2, 3};
  plant.send_to(junk, sizeof junk, server.local());
  bt::Request bye;
  bye.kind = bt::MessageKind::Bye;
  bye.seq = 12;
  plant.send_to(out, bt::encode_request(bye, true, out), server.local());
  t.join();
  EXPECT_EQ(stats.end, bt::ServeEnd::Bye);
  EXPECT_EQ(stats.requests, 2u);
  EXPECT_EQ(stats.resent, 1u);
  EXPECT_EQ(stats.dropped.short_datagrams, 1u);
  EXPECT_EQ(doubler.starts, 1);
  EXPECT_EQ(doubler.stops, 1);
}
