// The datagram codec: byte layout, round trips, every malformed class.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "bb/transport/codec.hpp"
#include "bb/transport/counters.hpp"

namespace bt = bb::transport;

namespace {
bt::Request sample_request() {
  bt::Request r;
  r.flags = bt::kFlagFirstHit;
  r.seq = 0x0102030405060708ull;
  r.step = 1234;
  r.t = 1.234;
  r.period = 1e-3;
  r.dt = 1e-3;
  r.sensors = {0.1, -0.2, 0.3 + 1e-17, -4.5e-300};
  return r;
}

double le_double(const std::uint8_t* p) {
  std::uint64_t bits = 0;
  for (int i = 7; i >= 0; --i) bits = (bits << 8) | p[i];
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
}  // namespace

TEST(TransportCodec, RawRequestIsFourLittleEndianDoubles) {
  std::uint8_t buf[bt::kMaxDatagram];
  const bt::Request r = sample_request();
  ASSERT_EQ(bt::encode_request(r, false, buf), 32u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(le_double(buf + 8 * i), r.sensors[i]);
  // 1.0 is 0x3ff0000000000000: its last byte goes last.
  bt::Request one;
  one.sensors = {1.0, 0, 0, 0};
  bt::encode_request(one, false, buf);
  EXPECT_EQ(buf[7], 0x3f);
  EXPECT_EQ(buf[6], 0xf0);
  EXPECT_EQ(buf[0], 0x00);
}

TEST(TransportCodec, FramedHeaderLayout) {
  std::uint8_t buf[bt::kMaxDatagram];
  ASSERT_EQ(bt::encode_request(sample_request(), true, buf), 80u);
  EXPECT_EQ(std::memcmp(buf, "BBX1", 4), 0);
  EXPECT_EQ(buf[4], 2);  // version, little-endian u16
  EXPECT_EQ(buf[5], 0);
  EXPECT_EQ(buf[6], 1);  // kind step
  EXPECT_EQ(buf[7], bt::kFlagFirstHit);
  EXPECT_EQ(buf[8], 0x08);  // seq, little-endian
  EXPECT_EQ(buf[15], 0x01);
  EXPECT_EQ(buf[16], 1234 & 0xff);
  EXPECT_EQ(le_double(buf + 24), 1.234);
  EXPECT_EQ(le_double(buf + 48 + 16), 0.3 + 1e-17);

  bt::Reply rep{bt::kFlagStopRequested, 42, -7.25, 0.01};
  ASSERT_EQ(bt::encode_reply(rep, true, buf), 32u);
  EXPECT_EQ(buf[6], 3);
  EXPECT_EQ(buf[7], bt::kFlagStopRequested);
  EXPECT_EQ(le_double(buf + 16), -7.25);
  EXPECT_EQ(le_double(buf + 24), 0.01);  // the controller's sample period
  ASSERT_EQ(bt::encode_reply(rep, false, buf), 8u);
  EXPECT_EQ(le_double(buf), -7.25);
}

TEST(TransportCodec, RoundTripsAreBitExact) {
  std::uint8_t buf[bt::kMaxDatagram];
  for (bool framed : {false, true}) {
    const bt::Request r = sample_request();
    const std::size_t n = bt::encode_request(r, framed, buf);
    bt::Request back;
    ASSERT_EQ(bt::decode_request(buf, n, framed, back), bt::Decode::Ok);
    for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(std::memcmp(&back.sensors[i], &r.sensors[i], 8), 0);
    if (framed) {
      EXPECT_EQ(back.seq, r.seq);
      EXPECT_EQ(back.step, r.step);
      EXPECT_EQ(back.t, r.t);
      EXPECT_EQ(back.flags, r.flags);
      EXPECT_EQ(back.kind, bt::MessageKind::Step);
    }
    const bt::Reply rep{0, 77, std::nextafter(1.0, 2.0)};
    const std::size_t m = bt::encode_reply(rep, framed, buf);
    bt::Reply rback;
    ASSERT_EQ(bt::decode_reply(buf, m, framed, rback), bt::Decode::Ok);
    EXPECT_EQ(rback.force, rep.force);
    if (framed) {
      EXPECT_EQ(rback.seq, 77u);
    }
  }
}

TEST(TransportCodec, ByeDecodes) {
  std::uint8_t buf[bt::kMaxDatagram];
  bt::Request bye;
  bye.kind = bt::MessageKind::Bye;
  bye.seq = 9;
  const std::size_t n = bt::encode_request(bye, true, buf);
  bt::Request back;
  ASSERT_EQ(bt::decode_request(buf, n, true, back), bt::Decode::Ok);
  EXPECT_EQ(back.kind, bt::MessageKind::Bye);
}

TEST(TransportCodec, EveryMalformedClass) {
  std::uint8_t buf[bt::kMaxDatagram];
  bt::Request req;
  bt::Reply rep;
  const std::size_t n = bt::encode_request(sample_request(), true, buf);
  EXPECT_EQ(bt::decode_request(buf, n - 1, true, req), bt::Decode::Short);
  EXPECT_EQ(bt::decode_request(buf, 0, true, req), bt::Decode::Short);
  EXPECT_EQ(bt::decode_request(buf, n + 1, true, req), bt::Decode::Long);
  EXPECT_EQ(bt::decode_request(buf, 31, false, req), bt::Decode::Short);
  EXPECT_EQ(bt::decode_request(buf, 33, false, req), bt::Decode::Long);
  buf[0] ^= 0xff;
  EXPECT_EQ(bt::decode_request(buf, n, true, req), bt::Decode::BadMagic);
  buf[0] ^= 0xff;
  buf[4] = 1;  // version 1: replies without the controller's sample period
  EXPECT_EQ(bt::decode_request(buf, n, true, req), bt::Decode::BadVersion);
  buf[4] = bt::kVersion;
  buf[6] = 3;  // a reply where a request belongs
  EXPECT_EQ(bt::decode_request(buf, n, true, req), bt::Decode::BadKind);
  buf[6] = 0;
  EXPECT_EQ(bt::decode_request(buf, n, true, req), bt::Decode::BadKind);
  buf[6] = 1;
  ASSERT_EQ(bt::decode_request(buf, n, true, req), bt::Decode::Ok);

  const std::size_t m = bt::encode_reply({0, 1, 2.0}, true, buf);
  EXPECT_EQ(bt::decode_reply(buf, m - 1, true, rep), bt::Decode::Short);
  EXPECT_EQ(bt::decode_reply(buf, m + 8, true, rep), bt::Decode::Long);
  EXPECT_EQ(bt::decode_reply(buf, 7, false, rep), bt::Decode::Short);
  EXPECT_EQ(bt::decode_reply(buf, 9, false, rep), bt::Decode::Long);
  buf[6] = 1;  // a request kind where a reply belongs
  EXPECT_EQ(bt::decode_reply(buf, m, true, rep), bt::Decode::BadKind);
}

TEST(TransportCodec, NonFiniteIsClassifiedButDecoded) {
  std::uint8_t buf[bt::kMaxDatagram];
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()}) {
    for (bool framed : {false, true}) {
      bt::Reply rep{0, 5, bad};
      const std::size_t m = bt::encode_reply(rep, framed, buf);
      bt::Reply back;
      EXPECT_EQ(bt::decode_reply(buf, m, framed, back), bt::Decode::NonFinite);
      if (framed) {
        EXPECT_EQ(back.seq, 5u);  // still matched to its request
      }
      bt::Request r = sample_request();
      r.sensors[2] = bad;
      const std::size_t n = bt::encode_request(r, framed, buf);
      bt::Request rback;
      EXPECT_EQ(bt::decode_request(buf, n, framed, rback), bt::Decode::NonFinite);
    }
  }
  bt::Request r = sample_request();
  r.t = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = bt::encode_request(r, true, buf);
  bt::Request back;
  EXPECT_EQ(bt::decode_request(buf, n, true, back), bt::Decode::NonFinite);
}

TEST(TransportCodec, RandomBytesNeverDecodeOkUnlessWellFormed) {
  // A cheap C++-side fuzz (the Python tests run hypothesis on both codecs).
  std::uint64_t state = 0x9e3779b97f4a7c15ull;
  auto next = [&state] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  std::uint8_t buf[bt::kMaxDatagram];
  for (int i = 0; i < 20000; ++i) {
    const std::size_t n = next() % bt::kMaxDatagram;
    for (std::size_t j = 0; j < n; ++j) buf[j] = static_cast<std::uint8_t>(next());
    if (i % 3 == 0 && n >= 8) std::memcpy(buf, "BBX1\x02\x00", 6);  // the current version
    bt::Request req;
    bt::Reply rep;
    const bt::Decode dq = bt::decode_request(buf, n, true, req);
    const bt::Decode dp = bt::decode_reply(buf, n, true, rep);
    if (dq == bt::Decode::Ok) {
      EXPECT_EQ(n, bt::kFramedRequestSize);
      for (double v : req.sensors) EXPECT_TRUE(std::isfinite(v));
    }
    if (dp == bt::Decode::Ok) {
      EXPECT_EQ(n, bt::kFramedReplySize);
      EXPECT_TRUE(std::isfinite(rep.force) && std::isfinite(rep.period));
    }
  }
}

TEST(TransportCounters, MalformedIsTheSumAndSummaryNamesAll) {
  bt::TransportCounters c;
  for (bt::Decode d : {bt::Decode::Short, bt::Decode::Long, bt::Decode::BadMagic, bt::Decode::BadVersion,
                       bt::Decode::BadKind, bt::Decode::NonFinite, bt::Decode::Ok}) {
    c.count(d);
  }
  EXPECT_EQ(c.malformed(), 5u);
  EXPECT_EQ(c.non_finite, 1u);
  const std::string s = c.summary();
  for (const char* key : {"timeouts=", "late=", "duplicate=", "out_of_order=", "malformed=5", "foreign="}) {
    EXPECT_NE(s.find(key), std::string::npos) << s;
  }
}
