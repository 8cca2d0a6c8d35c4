// Bindings of the built-in C++ blocks (blockbridge.blocks).
#include <pybind11/stl.h>

#include <limits>
#include <optional>

#include "bb/blocks/gain.hpp"
#include "bb/blocks/low_pass.hpp"
#include "bb/blocks/pid.hpp"
#include "bb/blocks/saturation.hpp"
#include "bb/blocks/sources.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/blocks/state_space.hpp"
#include "bb/blocks/sum.hpp"
#include "bind_engine.hpp"

namespace bbpy {

namespace py = pybind11;
namespace bl = bb::blocks;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
double period_of(std::optional<double> sample_time) { return sample_time.value_or(0.0); }

template <class B>
using NativeClass = py::class_<B, bb::Block, std::shared_ptr<B>>;
}  // namespace

void bind_blocks(py::module_& m) {
  NativeClass<bl::Pid>(m, "PID",
                       "Discrete PID, parallel form: kp*e + ki*integral(e) + kd*n*s/(s+n) e, e = setpoint - "
                       "measurement; backward-Euler derivative filter, forward-Euler integral, clamping "
                       "anti-windup, output limits.")
      .def(py::init([](double kp, double ki, double kd, double n, double b, double c, double u_min, double u_max,
                       double setpoint, bool setpoint_input, std::optional<double> sample_time,
                       const std::string& input, const std::string& output, const std::string& name) {
             bl::PidOptions o;
             o.kp = kp;
             o.ki = ki;
             o.kd = kd;
             o.n = n;
             o.b = b;
             o.c = c;
             o.u_min = u_min;
             o.u_max = u_max;
             o.setpoint = setpoint;
             o.setpoint_input = setpoint_input;
             o.sample_period = period_of(sample_time);
             o.measurement_port = input;
             o.output_port = output;
             return std::make_shared<bl::Pid>(o, name);
           }),
           py::arg("kp") = 0.0, py::arg("ki") = 0.0, py::arg("kd") = 0.0, py::arg("n") = 100.0,
           py::arg("b") = 1.0, py::arg("c") = 1.0, py::arg("u_min") = -kInf, py::arg("u_max") = kInf,
           py::arg("setpoint") = 0.0,
           py::arg("setpoint_input") = false, py::arg("sample_time") = py::none(), py::arg("input") = "phi",
           py::arg("output") = "force", py::arg("name") = "pid");

  NativeClass<bl::StateFeedback>(m, "StateFeedback", "u = nbar*r - K x, one scalar input per state.")
      .def(py::init([](std::vector<double> k, double nbar, double reference, bool reference_input,
                       std::vector<std::string> states, std::optional<double> sample_time, const std::string& output,
                       const std::string& name) {
             bl::StateFeedbackOptions o;
             o.k = std::move(k);
             o.nbar = nbar;
             o.reference = reference;
             o.reference_input = reference_input;
             o.state_ports = std::move(states);
             o.sample_period = period_of(sample_time);
             o.output_port = output;
             return std::make_shared<bl::StateFeedback>(std::move(o), name);
           }),
           py::arg("k"), py::arg("nbar") = 0.0, py::arg("reference") = 0.0, py::arg("reference_input") = false,
           py::arg("states") = std::vector<std::string>{"x", "x_dot", "phi", "phi_dot"},
           py::arg("sample_time") = py::none(), py::arg("output") = "force", py::arg("name") = "state_feedback");

  NativeClass<bl::LowPass>(m, "LowPass",
                           "First-order low-pass 1/(tau s + 1), tau = 1/(2 pi cutoff_hz), exact (ZOH) "
                           "discretization; not direct feedthrough.")
      .def(py::init([](double cutoff_hz, std::size_t width, double initial, std::optional<double> sample_time,
                       const std::string& input, const std::string& output, const std::string& name) {
             bl::LowPassOptions o;
             o.cutoff_hz = cutoff_hz;
             o.width = width;
             o.initial = initial;
             o.sample_period = period_of(sample_time);
             o.input_port = input;
             o.output_port = output;
             return std::make_shared<bl::LowPass>(o, name);
           }),
           py::arg("cutoff_hz"), py::arg("width") = 1, py::arg("initial") = 0.0, py::arg("sample_time") = py::none(),
           py::arg("input") = "u", py::arg("output") = "y", py::arg("name") = "low_pass");

  NativeClass<bl::StateSpace>(m, "StateSpace",
                              "Discrete state space x[k+1] = A x + B u, y = C x + D u, scalar named ports; "
                              "an input is direct feedthrough iff its column of D is nonzero.")
      .def(py::init([](std::vector<std::vector<double>> a, std::vector<std::vector<double>> b,
                       std::vector<std::vector<double>> c, std::vector<std::vector<double>> d,
                       std::vector<std::string> inputs, std::vector<std::string> outputs,
                       std::optional<std::vector<double>> x0, std::optional<double> sample_time,
                       const std::string& name) {
             bl::StateSpaceOptions o{std::move(a), std::move(b), std::move(c), std::move(d),
                                     x0.value_or(std::vector<double>{}), std::move(inputs), std::move(outputs),
                                     period_of(sample_time)};
             return std::make_shared<bl::StateSpace>(std::move(o), name);
           }),
           py::arg("A"), py::arg("B"), py::arg("C"), py::arg("D"), py::arg("inputs"), py::arg("outputs"),
           py::arg("x0") = py::none(), py::arg("sample_time") = py::none(), py::arg("name") = "state_space");

  NativeClass<bl::Saturation>(m, "Saturation", "y = clamp(u, lower, upper); ports 'u' -> 'y'.")
      .def(py::init<double, double, std::size_t, std::string>(), py::arg("lower"), py::arg("upper"),
           py::arg("width") = 1, py::arg("name") = "saturation");
  NativeClass<bl::Gain>(m, "Gain", "y = k u; ports 'u' -> 'y'.")
      .def(py::init<double, std::size_t, std::string>(), py::arg("k"), py::arg("width") = 1,
           py::arg("name") = "gain");
  NativeClass<bl::Sum>(m, "Sum", "y = sum of signs[i] * in<i>, signs like '+-'.")
      .def(py::init<const std::string&, std::size_t, std::string>(), py::arg("signs"), py::arg("width") = 1,
           py::arg("name") = "sum");
  NativeClass<bl::Constant>(m, "Constant", "y = value.")
      .def(py::init<std::vector<double>, std::string>(), py::arg("value"), py::arg("name") = "constant");
  NativeClass<bl::Step>(m, "Step", "y = initial before `time`, final from `time` on.")
      .def(py::init<double, double, double, std::string>(), py::arg("time"), py::arg("initial") = 0.0,
           py::arg("final") = 1.0, py::arg("name") = "step");
  NativeClass<bl::Pulse>(m, "Pulse", "y = amplitude during [delay + j period, delay + j period + width).")
      .def(py::init<double, double, double, double, std::string>(), py::arg("amplitude"), py::arg("period"),
           py::arg("width"), py::arg("delay") = 0.0, py::arg("name") = "pulse");
  NativeClass<bl::Sine>(m, "Sine", "y = bias + amplitude sin(2 pi frequency_hz t + phase).")
      .def(py::init<double, double, double, double, std::string>(), py::arg("amplitude"), py::arg("frequency_hz"),
           py::arg("phase") = 0.0, py::arg("bias") = 0.0, py::arg("name") = "sine");
}

}  // namespace bbpy
