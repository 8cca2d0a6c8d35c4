#include "transport_flags.hpp"


namespace bb::app {

namespace {
// An empty value would silently mean "no external controller" (the built-in one runs).
CLI::Validator non_empty(const std::string& what) {
  return CLI::Validator(
      [what](std::string& value) { return value.empty() ? "must not be empty: give " + what : std::string(); },
      what);
}
}  // namespace

void add_transport_flags(CLI::App& app, TransportFlags& f) {
  auto* remote = app.add_option("--udp-remote", f.udp_remote,
                                "external controller over UDP at HOST:PORT (replaces --controller)")
                     ->check(non_empty("HOST:PORT"));
  auto* shm = app.add_option("--shm", f.shm, "external controller over shared memory segment NAME (replaces --controller)")
                  ->check(non_empty("NAME"));
  remote->excludes(shm);
  app.add_option("--udp-local", f.udp_local, "UDP port (or HOST:PORT) to bind; 127.0.0.1, any free port by default")
      ->needs(remote)
      ->capture_default_str();
  app.add_flag("--framed", f.framed, "UDP with a header (magic, version, seq, step time): lockstep is checked")
      ->needs(remote);
  app.add_option("--timeout-ms", f.timeout_ms, "external controller: reply timeout per step, ms")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--startup-timeout-ms", f.startup_timeout_ms,
                 "external controller: how long the first step waits for the controller to come up, ms")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--on-timeout", f.on_timeout, "a missed reply: hold the last force, zero, or abort the run")
      ->check(CLI::IsMember({"hold", "zero", "abort"}))
      ->capture_default_str();
}

std::optional<transport::ExternalControllerOptions> external_options(const TransportFlags& f) {
  if (f.udp_remote.empty() && f.shm.empty()) return std::nullopt;
  transport::ExternalControllerOptions o;
  o.timeout = f.timeout_ms * 1e-3;
  o.startup_timeout = f.startup_timeout_ms * 1e-3;
  o.on_timeout = transport::parse_timeout_policy(f.on_timeout, "cartpole_sim");
  if (!f.shm.empty()) {
    o.transport = transport::TransportKind::Shm;
    o.shm_name = f.shm;
    return o;
  }
  o.transport = transport::TransportKind::Udp;
  o.remote = f.udp_remote;
  o.local = f.udp_local.find(':') == std::string::npos ? "127.0.0.1:" + f.udp_local : f.udp_local;
  o.framed = f.framed;
  return o;
}

}  // namespace bb::app
