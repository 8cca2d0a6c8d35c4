#include "bb/transport/endpoint.hpp"

#include <arpa/inet.h>

#include <cstring>

#include "bb/block_api/parameter_error.hpp"
#include "bb/transport/errors.hpp"

namespace bb::transport {

std::string errno_message(const std::string& what, int error) { return what + ": " + std::strerror(error); }

sockaddr_in Endpoint::sockaddr() const {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(address);
  a.sin_port = htons(port);
  return a;
}

Endpoint Endpoint::from(const sockaddr_in& a) { return {ntohl(a.sin_addr.s_addr), ntohs(a.sin_port)}; }

std::string Endpoint::to_string() const {
  char text[INET_ADDRSTRLEN] = {};
  const in_addr a{htonl(address)};
  inet_ntop(AF_INET, &a, text, sizeof text);
  return std::string(text) + ":" + std::to_string(port);
}

Endpoint make_endpoint(const std::string& host, long port, const std::string& owner, const std::string& parameter,
                       bool allow_port_zero) {
  Endpoint e;
  in_addr a{};
  if (host == "localhost") {
    e.address = 0x7f000001u;
  } else if (inet_pton(AF_INET, host.c_str(), &a) == 1) {
    e.address = ntohl(a.s_addr);
  } else {
    throw ParameterError(owner, parameter, "host '" + host + "' is not an IPv4 address (e.g. 127.0.0.1)");
  }
  if (port < (allow_port_zero ? 0 : 1) || port > 65535) {
    throw ParameterError(owner, parameter, static_cast<double>(port),
                         allow_port_zero ? "a port in 0..65535 (0 = any free port)" : "a port in 1..65535");
  }
  e.port = static_cast<std::uint16_t>(port);
  return e;
}

Endpoint parse_endpoint(const std::string& text, const std::string& owner, const std::string& parameter,
                        bool allow_port_zero) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    throw ParameterError(owner, parameter, "'" + text + "' is not HOST:PORT (e.g. 127.0.0.1:9000)");
  }
  const std::string port_text = text.substr(colon + 1);
  long port = -1;
  std::size_t used = 0;
  try {
    port = std::stol(port_text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != port_text.size()) {
    throw ParameterError(owner, parameter, "'" + text + "': port '" + port_text + "' is not a number");
  }
  return make_endpoint(text.substr(0, colon), port, owner, parameter, allow_port_zero);
}

}  // namespace bb::transport
