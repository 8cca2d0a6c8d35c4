#include "bb/transport/codec.hpp"

#include <cmath>
#include <cstring>

namespace bb::transport {

namespace {
void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_f64(std::uint8_t* p, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  put_u64(p, bits);
}
std::uint16_t get_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
double get_f64(const std::uint8_t* p) {
  const std::uint64_t bits = get_u64(p);
  double v = 0.0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

void put_header(std::uint8_t* p, MessageKind kind, std::uint8_t flags, std::uint64_t seq) {
  put_u32(p, kMagic);
  put_u16(p + 4, kVersion);
  p[6] = static_cast<std::uint8_t>(kind);
  p[7] = flags;
  put_u64(p + 8, seq);
}

// Another version of this protocol first (its sizes differ, and "bad
// version" says what is wrong), then size, magic, kind.
Decode check_framed(const std::uint8_t* p, std::size_t size, std::size_t expected) {
  if (size >= 6 && get_u32(p) == kMagic && get_u16(p + 4) != kVersion) return Decode::BadVersion;
  if (size < expected) return Decode::Short;
  if (size > expected) return Decode::Long;
  if (get_u32(p) != kMagic) return Decode::BadMagic;
  if (get_u16(p + 4) != kVersion) return Decode::BadVersion;
  return Decode::Ok;
}
}  // namespace

const char* to_string(Decode d) {
  switch (d) {
    case Decode::Ok:
      return "ok";
    case Decode::Short:
      return "short";
    case Decode::Long:
      return "long";
    case Decode::BadMagic:
      return "bad magic";
    case Decode::BadVersion:
      return "bad version";
    case Decode::BadKind:
      return "bad kind";
    case Decode::NonFinite:
      return "non-finite";
  }
  return "unknown";
}

std::size_t encode_request(const Request& r, bool framed, std::uint8_t* out) {
  std::uint8_t* payload = out;
  if (framed) {
    put_header(out, r.kind, r.flags, r.seq);
    put_u64(out + 16, static_cast<std::uint64_t>(r.step));
    put_f64(out + 24, r.t);
    put_f64(out + 32, r.period);
    put_f64(out + 40, r.dt);
    payload = out + 48;
  }
  for (std::size_t i = 0; i < kSensorCount; ++i) put_f64(payload + 8 * i, r.sensors[i]);
  return framed ? kFramedRequestSize : kRawRequestSize;
}

std::size_t encode_reply(const Reply& r, bool framed, std::uint8_t* out) {
  if (!framed) {
    put_f64(out, r.force);
    return kRawReplySize;
  }
  put_header(out, MessageKind::Reply, r.flags, r.seq);
  put_f64(out + 16, r.force);
  put_f64(out + 24, r.period);
  return kFramedReplySize;
}

Decode decode_request(const std::uint8_t* data, std::size_t size, bool framed, Request& out) {
  const std::uint8_t* payload = data;
  if (framed) {
    const Decode d = check_framed(data, size, kFramedRequestSize);
    if (d != Decode::Ok) return d;
    const std::uint8_t kind = data[6];
    if (kind != static_cast<std::uint8_t>(MessageKind::Step) && kind != static_cast<std::uint8_t>(MessageKind::Bye) &&
        kind != static_cast<std::uint8_t>(MessageKind::Probe)) {
      return Decode::BadKind;
    }
    out.kind = static_cast<MessageKind>(kind);
    out.flags = data[7];
    out.seq = get_u64(data + 8);
    out.step = static_cast<std::int64_t>(get_u64(data + 16));
    out.t = get_f64(data + 24);
    out.period = get_f64(data + 32);
    out.dt = get_f64(data + 40);
    payload = data + 48;
  } else {
    if (size < kRawRequestSize) return Decode::Short;
    if (size > kRawRequestSize) return Decode::Long;
  }
  bool finite = !framed || (std::isfinite(out.t) && std::isfinite(out.period) && std::isfinite(out.dt));
  for (std::size_t i = 0; i < kSensorCount; ++i) {
    out.sensors[i] = get_f64(payload + 8 * i);
    finite = finite && std::isfinite(out.sensors[i]);
  }
  return finite ? Decode::Ok : Decode::NonFinite;
}

Decode decode_reply(const std::uint8_t* data, std::size_t size, bool framed, Reply& out) {
  const std::uint8_t* payload = data;
  if (framed) {
    const Decode d = check_framed(data, size, kFramedReplySize);
    if (d != Decode::Ok) return d;
    if (data[6] != static_cast<std::uint8_t>(MessageKind::Reply)) return Decode::BadKind;
    out.flags = data[7];
    out.seq = get_u64(data + 8);
    out.period = get_f64(data + 24);
    payload = data + 16;
  } else {
    if (size < kRawReplySize) return Decode::Short;
    if (size > kRawReplySize) return Decode::Long;
  }
  out.force = get_f64(payload);
  const bool finite = std::isfinite(out.force) && (!framed || std::isfinite(out.period));
  return finite ? Decode::Ok : Decode::NonFinite;
}

}  // namespace bb::transport
