// Bindings of the transport: UdpController / ShmController (native blocks),
// and the C++ codec and shared-memory layout for the Python tests.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstddef>
#include <optional>

#include "bb/errors.hpp"
#include "bb/transport/codec.hpp"
#include "bb/transport/errors.hpp"
#include "bb/transport/external_controller.hpp"
#include "bb/transport/shm_channel.hpp"
#include "bind_engine.hpp"

namespace bbpy {

namespace py = pybind11;
namespace bt = bb::transport;

namespace {
// Distinct Python types for the two transports; one C++ block behind both.
struct UdpController : bt::ExternalController {
  using bt::ExternalController::ExternalController;
};
struct ShmController : bt::ExternalController {
  using bt::ExternalController::ExternalController;
};

void common_options(bt::ExternalControllerOptions& o, double timeout_ms, double startup_timeout_ms,
                    const std::string& on_timeout, std::uint64_t max_missed, std::optional<double> sample_time,
                    std::size_t record_round_trips, const std::string& owner) {
  o.timeout = timeout_ms * 1e-3;
  o.startup_timeout = startup_timeout_ms * 1e-3;
  o.on_timeout = bt::parse_timeout_policy(on_timeout, owner);
  o.max_missed = max_missed;
  o.sample_period = sample_time.value_or(0.0);
  o.record_round_trips = record_round_trips;
}

// 'HOST:PORT' from a str or a (str, int) tuple; anything else is a
// ParameterError naming `remote` and what it got (not pybind's cast error).
std::string remote_text(const py::object& remote, const std::string& owner) {
  if (py::isinstance<py::str>(remote)) return remote.cast<std::string>();
  if (py::isinstance<py::tuple>(remote) && py::len(remote) == 2) {
    const py::tuple t = remote.cast<py::tuple>();
    const bool port_is_int = py::isinstance<py::int_>(t[1]) && !py::isinstance<py::bool_>(t[1]);
    if (py::isinstance<py::str>(t[0]) && port_is_int) {
      // The port's decimal text: parse_endpoint checks its range (any size of int).
      return t[0].cast<std::string>() + ":" + py::str(t[1]).cast<std::string>();
    }
  }
  throw bb::ParameterError(owner, "remote",
                           "must be 'HOST:PORT' or (host: str, port: int), got " + py::repr(remote).cast<std::string>());
}

py::dict counters_dict(const bt::ExternalController& b) {
  py::dict d;
  for (const auto& [key, value] : b.counters().items()) d[py::str(key)] = value;
  return d;
}

py::array_t<double> round_trips(const bt::ExternalController& b) {
  const std::vector<double>& v = b.round_trips_ns();
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

py::tuple request_tuple(const bt::Request& r) {
  return py::make_tuple(static_cast<int>(r.kind), r.flags, r.seq, r.step, r.t, r.period, r.dt,
                        std::vector<double>(r.sensors.begin(), r.sensors.end()));
}

template <class B>
void external_properties(py::class_<B, bt::ExternalController, std::shared_ptr<B>>& c) {
  c.def_property_readonly("counters", [](const B& b) { return counters_dict(b); },
                          "What the link saw in the last run: requests, replies, timeouts, refused, late, "
                          "duplicate, out_of_order, unmatched (raw UDP), foreign, non_finite, malformed (and its classes).")
      .def_property_readonly("peer", &B::peer, "The link, in words (transport, peer, local end).")
      .def_property_readonly("sample_period", &B::run_period,
                             "The period the last run asked the controller at, s: sample_time, or the "
                             "controller's own period adopted at the first reply (framed UDP, shm; 0 before).")
      .def_property_readonly("round_trips_ns", [](const B& b) { return round_trips(b); },
                             "Send-to-reply times of the first record_round_trips replies of the last run, ns.");
}
}  // namespace

void bind_transport(py::module_& m) {
  py::class_<bt::ExternalController, bb::Block, std::shared_ptr<bt::ExternalController>>(
      m, "ExternalController", "A controller in another process, over UDP or shared memory, in lockstep.");

  py::class_<UdpController, bt::ExternalController, std::shared_ptr<UdpController>> udp(
      m, "UdpController",
      "External controller over UDP: inputs x, x_dot, phi, phi_dot, output force. At each hit it sends the "
      "inputs to `remote` and waits up to timeout_ms for the force. framed=False: Simulink-style raw "
      "float64 payloads (32 bytes out, 8 back); framed=True: a header with magic, version, sequence number "
      "and step time, so a reply is matched to its request. sample_time=None: framed, the controller's own "
      "period (adopted at the first reply); raw, every base step. Given, a framed controller with another "
      "period is an error.");
  udp.def(py::init([](const py::object& remote, int local_port, bool framed, double timeout_ms,
                      const std::string& on_timeout, std::optional<double> sample_time, const std::string& local_host,
                      double startup_timeout_ms, std::uint64_t max_missed, bool accept_any_port,
                      std::size_t record_round_trips, const std::string& name) {
             bt::ExternalControllerOptions o;
             o.transport = bt::TransportKind::Udp;
             o.remote = remote_text(remote, "UdpController '" + name + "'");
             o.local = local_host + ":" + std::to_string(local_port);
             o.framed = framed;
             o.accept_any_port = accept_any_port;
             common_options(o, timeout_ms, startup_timeout_ms, on_timeout, max_missed, sample_time,
                            record_round_trips, "UdpController '" + name + "'");
             return std::make_shared<UdpController>(std::move(o), name);
           }),
           py::arg("remote"), py::arg("local_port") = 0, py::arg("framed") = true, py::arg("timeout_ms") = 1000.0,
           py::arg("on_timeout") = "abort", py::arg("sample_time") = py::none(), py::arg("local_host") = "127.0.0.1",
           py::arg("startup_timeout_ms") = 5000.0, py::arg("max_missed") = 0, py::arg("accept_any_port") = false,
           py::arg("record_round_trips") = 0, py::arg("name") = "udp_controller")
      .def_property_readonly("local_port", &UdpController::local_port, "The bound local UDP port.");
  external_properties(udp);

  py::class_<ShmController, bt::ExternalController, std::shared_ptr<ShmController>> shm(
      m, "ShmController",
      "External controller over a POSIX shared-memory segment made by the controller (blockbridge.transport."
      "serve(..., shm=segment)): sequence-counter handshake, spin then futex. Inputs x, x_dot, phi, phi_dot, "
      "output force.");
  shm.def(py::init([](const std::string& segment, double timeout_ms, const std::string& on_timeout,
                      std::optional<double> sample_time, double startup_timeout_ms, std::uint64_t max_missed,
                      double spin_us, std::size_t record_round_trips, const std::string& name) {
             bt::ExternalControllerOptions o;
             o.transport = bt::TransportKind::Shm;
             o.shm_name = segment;
             o.spin = spin_us * 1e-6;
             common_options(o, timeout_ms, startup_timeout_ms, on_timeout, max_missed, sample_time,
                            record_round_trips, "ShmController '" + name + "'");
             return std::make_shared<ShmController>(std::move(o), name);
           }),
           py::arg("segment"), py::arg("timeout_ms") = 1000.0, py::arg("on_timeout") = "abort",
           py::arg("sample_time") = py::none(), py::arg("startup_timeout_ms") = 5000.0, py::arg("max_missed") = 0,
           py::arg("spin_us") = 50.0, py::arg("record_round_trips") = 0, py::arg("name") = "shm_controller")
      .def_property_readonly("segment", [](const ShmController& b) { return b.options().shm_name; },
                             "The segment name, '/name'.");
  external_properties(shm);

  // The C++ codec, for the Python codec's tests (byte-for-byte equality, fuzzing).
  m.def(
      "_transport_encode_request",
      [](int kind, int flags, std::uint64_t seq, std::int64_t step, double t, double period, double dt,
         std::vector<double> sensors, bool framed) {
        bt::Request r;
        r.kind = static_cast<bt::MessageKind>(kind);
        r.flags = static_cast<std::uint8_t>(flags);
        r.seq = seq;
        r.step = step;
        r.t = t;
        r.period = period;
        r.dt = dt;
        for (std::size_t i = 0; i < bt::kSensorCount && i < sensors.size(); ++i) r.sensors[i] = sensors[i];
        std::uint8_t buf[bt::kMaxDatagram];
        const std::size_t n = bt::encode_request(r, framed, buf);
        return py::bytes(reinterpret_cast<const char*>(buf), n);
      },
      py::arg("kind"), py::arg("flags"), py::arg("seq"), py::arg("step"), py::arg("t"), py::arg("period"),
      py::arg("dt"), py::arg("sensors"), py::arg("framed"));
  m.def(
      "_transport_encode_reply",
      [](int flags, std::uint64_t seq, double force, bool framed, double period) {
        std::uint8_t buf[bt::kMaxDatagram];
        const std::size_t n =
            bt::encode_reply(bt::Reply{static_cast<std::uint8_t>(flags), seq, force, period}, framed, buf);
        return py::bytes(reinterpret_cast<const char*>(buf), n);
      },
      py::arg("flags"), py::arg("seq"), py::arg("force"), py::arg("framed"), py::arg("period") = 0.0);
  m.def(
      "_transport_decode_request",
      [](const py::bytes& data, bool framed) {
        const std::string s = data;
        bt::Request r;
        const bt::Decode d =
            bt::decode_request(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), framed, r);
        const bool decoded = d == bt::Decode::Ok || d == bt::Decode::NonFinite;
        return py::make_tuple(bt::to_string(d), decoded ? py::object(request_tuple(r)) : py::object(py::none()));
      },
      py::arg("data"), py::arg("framed"));
  m.def(
      "_transport_decode_reply",
      [](const py::bytes& data, bool framed) {
        const std::string s = data;
        bt::Reply r;
        const bt::Decode d = bt::decode_reply(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), framed, r);
        const bool decoded = d == bt::Decode::Ok || d == bt::Decode::NonFinite;
        return py::make_tuple(bt::to_string(d),
                              decoded ? py::object(py::make_tuple(r.flags, r.seq, r.force, r.period)) : py::object(py::none()));
      },
      py::arg("data"), py::arg("framed"));
  m.def("_transport_shm_layout", [] {
    py::dict d;
#define BB_OFFSET(field) d[#field] = offsetof(bt::ShmLayout, field)
    BB_OFFSET(magic);
    BB_OFFSET(version);
    BB_OFFSET(size);
    BB_OFFSET(state);
    BB_OFFSET(controller_pid);
    BB_OFFSET(plant_pid);
    BB_OFFSET(req_begin);
    BB_OFFSET(req_seq);
    BB_OFFSET(req_waiting);
    BB_OFFSET(req_kind);
    BB_OFFSET(req_flags);
    BB_OFFSET(step);
    BB_OFFSET(t);
    BB_OFFSET(period);
    BB_OFFSET(dt);
    BB_OFFSET(sensors);
    BB_OFFSET(rep_seq);
    BB_OFFSET(rep_waiting);
    BB_OFFSET(rep_flags);
    BB_OFFSET(force);
    BB_OFFSET(rep_period);
#undef BB_OFFSET
    d["sizeof"] = sizeof(bt::ShmLayout);
    d["magic_value"] = bt::kShmMagic;
    d["version_value"] = bt::kShmVersion;
    return d;
  });

}

}  // namespace bbpy
