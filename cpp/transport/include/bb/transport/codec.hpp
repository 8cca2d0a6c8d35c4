// The datagram codec: pure functions, explicit little-endian bytes.
//
// Raw mode (Simulink-compatible, no header):
//   request  32 bytes: x, x_dot, phi, phi_dot as float64 little-endian
//   reply     8 bytes: force as float64 little-endian
//
// Framed mode, version 2: a 16-byte header, then the body.
//   off size  field
//     0   4   magic   0x31584242 (the bytes "BBX1")
//     4   2   version 2 (u16); version 1 had no sample period in the reply
//     6   1   kind    1 step request, 2 bye (the run ended), 3 reply,
//                     4 probe ("still there?": not answered; a dead peer's
//                     port refuses it) (u8)
//     7   1   flags   request: bit0 first hit of a run;
//                     reply:   bit0 the controller requests a stop,
//                              bit1 the controller failed (force invalid)
//     8   8   seq     u64; a reply echoes its request's seq
//   request / bye / probe body (64 bytes, 80 in all; zeros in a bye or probe):
//    16   8   step    i64, the major step index k
//    24   8   t       f64, simulation time t_k (the step time), s
//    32   8   period  f64, the plant block's sample period, s; 0 on a first
//                     hit when the block adopts the controller's period
//    40   8   dt      f64, the engine's base step, s
//    48  32   x, x_dot, phi, phi_dot  f64
//   reply body (16 bytes, 32 in all):
//    16   8   force   f64
//    24   8   period  f64, the controller's own sample period, s (0: it has
//                     none and runs at the plant's); the plant adopts it or
//                     refuses a mismatch at the first hit
// Integers are unsigned little-endian unless noted; f64 is IEEE 754
// binary64 in little-endian byte order. Python's struct formats:
// request "<IHBBQqddd4d", reply "<IHBBQdd".
//
// Raw mode has no header, so it carries no sample period: the plant's
// sample_time is the only one, and the controller must be told its own.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace bb::transport {

constexpr std::uint32_t kMagic = 0x31584242u;  // "BBX1"
constexpr std::uint16_t kVersion = 2;
constexpr std::size_t kSensorCount = 4;
constexpr std::size_t kRawRequestSize = 8 * kSensorCount;  // 32
constexpr std::size_t kRawReplySize = 8;
constexpr std::size_t kHeaderSize = 16;
constexpr std::size_t kFramedRequestSize = kHeaderSize + 32 + 8 * kSensorCount;  // 80
constexpr std::size_t kFramedReplySize = kHeaderSize + 16;                        // 32
// Large enough for any datagram this codec writes, with room to see that a
// received one is too long.
constexpr std::size_t kMaxDatagram = 128;

enum class MessageKind : std::uint8_t { Step = 1, Bye = 2, Reply = 3, Probe = 4 };

constexpr std::uint8_t kFlagFirstHit = 0x01;         // request
constexpr std::uint8_t kFlagStopRequested = 0x01;    // reply
constexpr std::uint8_t kFlagControllerFailed = 0x02; // reply

struct Request {
  MessageKind kind = MessageKind::Step;
  std::uint8_t flags = 0;
  std::uint64_t seq = 0;
  std::int64_t step = 0;
  double t = 0.0;
  double period = 0.0;
  double dt = 0.0;
  std::array<double, kSensorCount> sensors{};  // x, x_dot, phi, phi_dot
};

struct Reply {
  std::uint8_t flags = 0;
  std::uint64_t seq = 0;
  double force = 0.0;
  double period = 0.0;  // the controller's sample period, s (framed; 0: none)
};

// What decoding a datagram found. Anything but Ok means: count and drop
// (NonFinite: the message is well formed and decoded, but carries a NaN or
// an infinity).
enum class Decode : std::uint8_t { Ok, Short, Long, BadMagic, BadVersion, BadKind, NonFinite };
const char* to_string(Decode d);

// Encoders write into `out` (at least kMaxDatagram bytes) and return the
// datagram's size. In raw mode only the payload is written.
std::size_t encode_request(const Request& r, bool framed, std::uint8_t* out);
std::size_t encode_reply(const Reply& r, bool framed, std::uint8_t* out);

// Decoders classify `size` bytes at `data`. In raw mode the header fields
// of `out` are left as they were. A bye or probe decodes as Ok with its kind.
Decode decode_request(const std::uint8_t* data, std::size_t size, bool framed, Request& out);
Decode decode_reply(const std::uint8_t* data, std::size_t size, bool framed, Reply& out);

}  // namespace bb::transport
