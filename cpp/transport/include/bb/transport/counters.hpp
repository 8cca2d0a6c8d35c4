// What an external controller's link saw during a run.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bb/transport/codec.hpp"

namespace bb::transport {

struct TransportCounters {
  std::uint64_t requests = 0;      // requests sent (one per sample hit; resends not counted)
  std::uint64_t replies = 0;       // replies accepted (matched to the current request)
  std::uint64_t timeouts = 0;      // hits with no reply within the timeout
  std::uint64_t refused = 0;       // hits that found no peer (UDP: connection refused; shm: controller gone)
  std::uint64_t late = 0;          // replies to a request that had already timed out
  std::uint64_t duplicate = 0;     // replies to a request already answered
  std::uint64_t out_of_order = 0;  // replies to a request not yet sent (seq ahead)
  // Raw UDP: replies found queued before a request was sent (drained). Raw
  // replies carry no seq, so each is a duplicate or a reply that came after
  // its timeout, and which one cannot be told; nor can a duplicate that
  // arrives after the next request went out be told from that request's
  // reply (it is taken, and the real reply is counted here one hit later).
  std::uint64_t unmatched = 0;
  std::uint64_t foreign = 0;       // datagrams from an address other than the peer
  std::uint64_t non_finite = 0;    // replies carrying NaN or inf
  // Malformed datagrams, by class; malformed() is their sum.
  std::uint64_t short_datagrams = 0;
  std::uint64_t long_datagrams = 0;
  std::uint64_t bad_magic = 0;
  std::uint64_t bad_version = 0;
  std::uint64_t bad_kind = 0;
  std::uint64_t bad_counts = 0;  // framed: a reply for another number of values

  std::uint64_t malformed() const {
    return short_datagrams + long_datagrams + bad_magic + bad_version + bad_kind + bad_counts;
  }
  // Counts a decode failure in its class (Ok and NonFinite are not malformed).
  void count(Decode d);
  // Name -> value, every counter and "malformed", in a fixed order.
  std::vector<std::pair<std::string, std::uint64_t>> items() const;
  // "requests=... replies=... timeouts=..." (one line).
  std::string summary() const;
};

}  // namespace bb::transport
