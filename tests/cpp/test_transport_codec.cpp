// The datagram codec: byte layout, round trips for any counts, every
// malformed class.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "bb/transport/codec.hpp"
#include "bb/transport/counters.hpp"

namespace bt = bb::transport;

namespace {
bt::Request sample_request(const bt::Shape& shape = {}) {
  bt::Request r;
  r.flags = bt::kFlagFirstHit;
  r.seq = 0x0102030405060708ull;
  r.step = 1234;
  r.t = 1.234;
  r.period = 1e-3;
  r.dt = 1e-3;
  r.shape = shape;
  for (std::size_t i = 0; i < shape.sensors; ++i) r.sensors[i] = 0.1 * static_cast<double>(i + 1) + 1e-17 - 4.5e-300;
  return r;
}

bt::Reply sample_reply(const bt::Shape& shape = {}) {
  bt::Reply r;
  r.flags = bt::kFlagStopRequested;
  r.seq = 42;
  r.period = 0.01;
  r.shape = shape;
  for (std::size_t i = 0; i < shape.actuators; ++i) r.actuators[i] = -7.25 + std::nextafter(static_cast<double>(i), 1e9);
  return r;
}

double le_double(const std::uint8_t* p) {
  std::uint64_t bits = 0;
  for (int i = 7; i >= 0; --i) bits = (bits << 8) | p[i];
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
unsigned le_u16(const std::uint8_t* p) { return p[0] | (p[1] << 8); }

const bt::Shape kShapes[] = {{4, 1}, {2, 2}, {7, 3}, {1, bt::kMaxValues}, {bt::kMaxValues, 1}};
}  // namespace

TEST(TransportCodec, RawRequestIsNLittleEndianDoublesAndTheReplyM) {
  std::uint8_t buf[bt::kMaxDatagram];
  for (const bt::Shape& shape : kShapes) {
    const bt::Request r = sample_request(shape);
    ASSERT_EQ(bt::encode_request(r, false, buf), 8 * shape.sensors);
    for (std::size_t i = 0; i < shape.sensors; ++i) EXPECT_EQ(le_double(buf + 8 * i), r.sensors[i]);
    const bt::Reply rep = sample_reply(shape);
    ASSERT_EQ(bt::encode_reply(rep, false, buf), 8 * shape.actuators);
    for (std::size_t i = 0; i < shape.actuators; ++i) EXPECT_EQ(le_double(buf + 8 * i), rep.actuators[i]);
  }
  // 1.0 is 0x3ff0000000000000: its last byte goes last.
  bt::Request one;
  one.sensors[0] = 1.0;
  bt::encode_request(one, false, buf);
  EXPECT_EQ(buf[7], 0x3f);
  EXPECT_EQ(buf[6], 0xf0);
  EXPECT_EQ(buf[0], 0x00);
}

TEST(TransportCodec, FramedHeaderLayout) {
  std::uint8_t buf[bt::kMaxDatagram];
  const bt::Shape shape{2, 3};
  ASSERT_EQ(bt::encode_request(sample_request(shape), true, buf), 56u + 16u);
  EXPECT_EQ(std::memcmp(buf, "BBX1", 4), 0);
  EXPECT_EQ(le_u16(buf + 4), 3u);  // version
  EXPECT_EQ(buf[6], 1);           // kind step
  EXPECT_EQ(buf[7], bt::kFlagFirstHit);
  EXPECT_EQ(buf[8], 0x08);  // seq, little-endian
  EXPECT_EQ(buf[15], 0x01);
  EXPECT_EQ(le_u16(buf + 16), 2u);  // sensor_count
  EXPECT_EQ(le_u16(buf + 18), 3u);  // actuator_count
  EXPECT_EQ(buf[20] | buf[21] | buf[22] | buf[23], 0);  // reserved
  EXPECT_EQ(buf[24], 1234 & 0xff);
  EXPECT_EQ(le_double(buf + 32), 1.234);
  EXPECT_EQ(le_double(buf + 56 + 8), sample_request(shape).sensors[1]);

  ASSERT_EQ(bt::encode_reply(sample_reply(shape), true, buf), 32u + 24u);
  EXPECT_EQ(buf[6], 3);
  EXPECT_EQ(buf[7], bt::kFlagStopRequested);
  EXPECT_EQ(le_u16(buf + 16), 2u);
  EXPECT_EQ(le_u16(buf + 18), 3u);
  EXPECT_EQ(le_double(buf + 24), 0.01);  // the controller's sample period
  EXPECT_EQ(le_double(buf + 32 + 16), sample_reply(shape).actuators[2]);
  // The cart-pole's: 88 bytes out, 40 back.
  EXPECT_EQ(bt::encode_request(sample_request(), true, buf), 88u);
  EXPECT_EQ(bt::encode_reply(sample_reply(), true, buf), 40u);
  EXPECT_EQ(bt::framed_request_size(bt::Shape{}), 88u);
  EXPECT_LE(bt::framed_request_size(bt::Shape{bt::kMaxValues, bt::kMaxValues}), 1472u);  // one Ethernet frame
}

TEST(TransportCodec, RoundTripsAreBitExactForAnyCounts) {
  std::uint8_t buf[bt::kMaxDatagram];
  for (const bt::Shape& shape : kShapes) {
    for (bool framed : {false, true}) {
      const bt::Request r = sample_request(shape);
      const std::size_t n = bt::encode_request(r, framed, buf);
      bt::Request back;
      ASSERT_EQ(bt::decode_request(buf, n, framed, shape, back), bt::Decode::Ok);
      EXPECT_EQ(back.shape, shape);
      for (std::size_t i = 0; i < shape.sensors; ++i) EXPECT_EQ(std::memcmp(&back.sensors[i], &r.sensors[i], 8), 0);
      if (framed) {
        EXPECT_EQ(back.seq, r.seq);
        EXPECT_EQ(back.step, r.step);
        EXPECT_EQ(back.t, r.t);
        EXPECT_EQ(back.flags, r.flags);
        EXPECT_EQ(back.kind, bt::MessageKind::Step);
      }
      const bt::Reply rep = sample_reply(shape);
      const std::size_t m = bt::encode_reply(rep, framed, buf);
      bt::Reply rback;
      ASSERT_EQ(bt::decode_reply(buf, m, framed, shape, rback), bt::Decode::Ok);
      for (std::size_t i = 0; i < shape.actuators; ++i) EXPECT_EQ(rback.actuators[i], rep.actuators[i]);
      if (framed) {
        EXPECT_EQ(rback.seq, 42u);
        EXPECT_EQ(rback.period, 0.01);
      }
    }
  }
}

TEST(TransportCodec, ByeAndProbeCarryNoValues) {
  std::uint8_t buf[bt::kMaxDatagram];
  for (bt::MessageKind kind : {bt::MessageKind::Bye, bt::MessageKind::Probe}) {
    bt::Request bye;
    bye.kind = kind;
    bye.seq = 9;
    bye.shape = {5, 2};
    const std::size_t n = bt::encode_request(bye, true, buf);
    EXPECT_EQ(n, 56u);
    bt::Request back;
    // Counts are not checked: a bye or probe has no values to read.
    ASSERT_EQ(bt::decode_request(buf, n, true, bt::Shape{}, back), bt::Decode::Ok);
    EXPECT_EQ(back.kind, kind);
    EXPECT_EQ(back.seq, 9u);
  }
}

TEST(TransportCodec, OtherCountsAreBadCountsAndTellThem) {
  std::uint8_t buf[bt::kMaxDatagram];
  const bt::Shape theirs{2, 2};
  bt::Request req;
  std::size_t n = bt::encode_request(sample_request(theirs), true, buf);
  ASSERT_EQ(bt::decode_request(buf, n, true, bt::Shape{}, req), bt::Decode::BadCounts);
  EXPECT_EQ(req.shape, theirs);
  EXPECT_EQ(req.seq, sample_request().seq);  // so the refusal can be matched to it
  // Also when truncated to its header: the counts are what is wrong.
  ASSERT_EQ(bt::decode_request(buf, bt::wire::kHeaderSize, true, bt::Shape{}, req), bt::Decode::BadCounts);
  bt::Reply rep;
  n = bt::encode_reply(sample_reply(theirs), true, buf);
  ASSERT_EQ(bt::decode_reply(buf, n, true, bt::Shape{}, rep), bt::Decode::BadCounts);
  EXPECT_EQ(rep.shape, theirs);
  EXPECT_EQ(rep.seq, 42u);
  EXPECT_EQ(bt::to_string(theirs), "2 sensor values and 2 actuator values");
  EXPECT_EQ(bt::to_string(bt::Shape{}), "4 sensor values and 1 actuator value");
  // Raw mode has no counts: only the size tells.
  n = bt::encode_request(sample_request(theirs), false, buf);
  EXPECT_EQ(bt::decode_request(buf, n, false, bt::Shape{}, req), bt::Decode::Short);
  n = bt::encode_reply(sample_reply(theirs), false, buf);
  EXPECT_EQ(bt::decode_reply(buf, n, false, bt::Shape{}, rep), bt::Decode::Long);
}

TEST(TransportCodec, EveryMalformedClass) {
  std::uint8_t buf[bt::kMaxDatagram];
  const bt::Shape shape{};
  bt::Request req;
  bt::Reply rep;
  const std::size_t n = bt::encode_request(sample_request(), true, buf);
  EXPECT_EQ(bt::decode_request(buf, n - 1, true, shape, req), bt::Decode::Short);
  EXPECT_EQ(bt::decode_request(buf, 0, true, shape, req), bt::Decode::Short);
  EXPECT_EQ(bt::decode_request(buf, 23, true, shape, req), bt::Decode::Short);
  EXPECT_EQ(bt::decode_request(buf, n + 1, true, shape, req), bt::Decode::Long);
  EXPECT_EQ(bt::decode_request(buf, 31, false, shape, req), bt::Decode::Short);
  EXPECT_EQ(bt::decode_request(buf, 33, false, shape, req), bt::Decode::Long);
  buf[0] ^= 0xff;
  EXPECT_EQ(bt::decode_request(buf, n, true, shape, req), bt::Decode::BadMagic);
  buf[0] ^= 0xff;
  buf[4] = 2;  // version 2: 4 sensors and 1 force, a 16-byte header
  EXPECT_EQ(bt::decode_request(buf, n, true, shape, req), bt::Decode::BadVersion);
  EXPECT_EQ(bt::decode_request(buf, 80, true, shape, req), bt::Decode::BadVersion);  // a v2 request's size
  EXPECT_EQ(bt::peer_version(buf, n), 2u);
  buf[4] = bt::kVersion;
  buf[6] = 3;  // a reply where a request belongs
  EXPECT_EQ(bt::decode_request(buf, n, true, shape, req), bt::Decode::BadKind);
  buf[6] = 0;
  EXPECT_EQ(bt::decode_request(buf, n, true, shape, req), bt::Decode::BadKind);
  buf[6] = 1;
  ASSERT_EQ(bt::decode_request(buf, n, true, shape, req), bt::Decode::Ok);

  const std::size_t m = bt::encode_reply(sample_reply(), true, buf);
  EXPECT_EQ(bt::decode_reply(buf, m - 1, true, shape, rep), bt::Decode::Short);
  EXPECT_EQ(bt::decode_reply(buf, m + 8, true, shape, rep), bt::Decode::Long);
  EXPECT_EQ(bt::decode_reply(buf, 7, false, shape, rep), bt::Decode::Short);
  EXPECT_EQ(bt::decode_reply(buf, 9, false, shape, rep), bt::Decode::Long);
  buf[6] = 1;  // a request kind where a reply belongs
  EXPECT_EQ(bt::decode_reply(buf, m, true, shape, rep), bt::Decode::BadKind);
}

TEST(TransportCodec, NonFiniteIsClassifiedButDecoded) {
  std::uint8_t buf[bt::kMaxDatagram];
  const bt::Shape shape{3, 2};
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()}) {
    for (bool framed : {false, true}) {
      bt::Reply rep = sample_reply(shape);
      rep.seq = 5;
      rep.actuators[1] = bad;
      const std::size_t m = bt::encode_reply(rep, framed, buf);
      bt::Reply back;
      EXPECT_EQ(bt::decode_reply(buf, m, framed, shape, back), bt::Decode::NonFinite);
      if (framed) {
        EXPECT_EQ(back.seq, 5u);  // still matched to its request
      }
      bt::Request r = sample_request(shape);
      r.sensors[2] = bad;
      const std::size_t n = bt::encode_request(r, framed, buf);
      bt::Request rback;
      EXPECT_EQ(bt::decode_request(buf, n, framed, shape, rback), bt::Decode::NonFinite);
    }
  }
  bt::Request r = sample_request();
  r.t = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = bt::encode_request(r, true, buf);
  bt::Request back;
  EXPECT_EQ(bt::decode_request(buf, n, true, bt::Shape{}, back), bt::Decode::NonFinite);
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
  const bt::Shape shape{2, 2};
  for (int i = 0; i < 20000; ++i) {
    const std::size_t n = next() % bt::kMaxDatagram;
    for (std::size_t j = 0; j < n; ++j) buf[j] = static_cast<std::uint8_t>(next());
    if (i % 3 == 0 && n >= 24) std::memcpy(buf, "BBX1\x03\x00", 6);  // the current version
    if (i % 6 == 0 && n >= 24) std::memcpy(buf + 16, "\x02\x00\x02\x00", 4);  // and our counts
    bt::Request req;
    bt::Reply rep;
    const bt::Decode dq = bt::decode_request(buf, n, true, shape, req);
    const bt::Decode dp = bt::decode_reply(buf, n, true, shape, rep);
    if (dq == bt::Decode::Ok && req.kind == bt::MessageKind::Step) {
      EXPECT_EQ(n, bt::framed_request_size(shape));
      for (std::size_t k = 0; k < shape.sensors; ++k) EXPECT_TRUE(std::isfinite(req.sensors[k]));
    }
    if (dp == bt::Decode::Ok) {
      EXPECT_EQ(n, bt::framed_reply_size(shape));
      EXPECT_TRUE(std::isfinite(rep.actuators[0]) && std::isfinite(rep.actuators[1]) && std::isfinite(rep.period));
    }
  }
}

TEST(TransportCounters, MalformedIsTheSumAndSummaryNamesAll) {
  bt::TransportCounters c;
  for (bt::Decode d : {bt::Decode::Short, bt::Decode::Long, bt::Decode::BadMagic, bt::Decode::BadVersion,
                       bt::Decode::BadKind, bt::Decode::BadCounts, bt::Decode::NonFinite, bt::Decode::Ok}) {
    c.count(d);
  }
  EXPECT_EQ(c.malformed(), 6u);
  EXPECT_EQ(c.non_finite, 1u);
  const std::string s = c.summary();
  for (const char* key :
       {"timeouts=", "late=", "duplicate=", "out_of_order=", "malformed=6", "foreign=", "bad_counts=1"}) {
    EXPECT_NE(s.find(key), std::string::npos) << s;
  }
}
