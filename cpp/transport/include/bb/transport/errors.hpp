// Errors of the transport layer.
#pragma once

#include <stdexcept>
#include <string>

namespace bb::transport {

// A socket or shared-memory operation failed, or the peer is gone / silent.
// The message names the peer (address or segment) and what happened.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A local UDP endpoint could not be bound (in use, not an address of this
// machine): the caller's configuration, not the peer, is at fault.
class BindError : public TransportError {
 public:
  using TransportError::TransportError;
};

// "what: strerror(errno)" for the current errno.
std::string errno_message(const std::string& what, int error);

}  // namespace bb::transport
