// Bindings of the built-in C++ blocks (blockbridge.blocks).
#include <pybind11/stl.h>

#include <limits>
#include <optional>

#include "bb/blocks/gain.hpp"
#include "bb/blocks/low_pass.hpp"
#include "bb/blocks/pid.hpp"
#include "bb/blocks/rate_limiter.hpp"
#include "bb/blocks/saturation.hpp"
#include "bb/blocks/sources.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/blocks/state_space.hpp"
#include "bb/blocks/sum.hpp"
#include "arg_convert.hpp"
#include "bind_engine.hpp"
#include "loose_arg.hpp"

namespace bbpy {

namespace py = pybind11;
namespace bl = bb::blocks;

namespace {
double period_of(std::optional<double> sample_time) { return sample_time.value_or(0.0); }

template <class B>
using NativeClass = py::class_<B, bb::Block, std::shared_ptr<B>>;

// The simple blocks take Loose arguments, so a wrong type is a
// ParameterError naming the block and the parameter (see loose_arg.hpp).
using Num = Loose<AsFloat>;
using Int = Loose<AsInt>;
using Str = Loose<AsStr>;
double number(const char* owner, const char* key, const Num& v) { return to_number(owner, key, v.object); }
std::string text(const char* owner, const char* key, const Str& v) { return to_str(owner, key, v.object); }
std::size_t port_width(const char* owner, const Int& v) {
  return static_cast<std::size_t>(to_whole(owner, "width", v.object, 1, std::numeric_limits<int>::max()));
}
// The docstring of every block's `parameters` property.
constexpr const char* kParametersDoc =
    "The parameters the block computes with, as it holds them now (read-only; blockbridge.codegen reads them).";
}  // namespace

void bind_blocks(py::module_& m) {
  const bl::PidOptions pid;
  const bl::StateFeedbackOptions feedback;
  const bl::LowPassOptions low_pass;
  const bl::RateLimiterOptions rate_limiter;
  NativeClass<bl::Pid>(m, "PID",
                       "Discrete PID, parallel form: kp*e + ki*integral(e) + kd*n*s/(s+n) e, e = setpoint - "
                       "measurement; backward-Euler derivative filter, forward-Euler integral, clamping "
                       "anti-windup, output limits.\n\n"
                       "Two-degree-of-freedom form: u = kp (b r - y) + ki integral(r - y) + "
                       "kd n s/(s + n) (c r - y); b = c = 1 is the plain PID, c = 0 is derivative on "
                       "measurement (for cascades, whose reference moves).\n"
                       "Ports: input `input` (width 1, the measurement, default 'phi', rad), plus 'setpoint' "
                       "(width 1) when setpoint_input=True; output `output` (width 1, default 'force', N): the "
                       "cart-pole loop's, as the C++ block's defaults. "
                       "Direct feedthrough.\n"
                       "Parameters: kp, ki (1/s), kd (s) gains; n: derivative filter coefficient, rad/s; "
                       "b, c: setpoint weights of the proportional and derivative terms; "
                       "u_min, u_max: output limits; setpoint: used unless setpoint_input; sample_time: "
                       "period in s (None: every base step); u_offset: added to the output before the "
                       "limits (the input at an operating point).")
      .def(py::init([](double kp, double ki, double kd, double n, double b, double c, double u_min, double u_max,
                       double setpoint, bool setpoint_input, std::optional<double> sample_time,
                       const std::string& input, const std::string& output, const std::string& name,
                       double u_offset) {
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
             o.u_offset = u_offset;
             return std::make_shared<bl::Pid>(o, name);
           }),
           // Every default is the C++ block's (bb::blocks::PidOptions{}).
           py::arg("kp") = pid.kp, py::arg("ki") = pid.ki, py::arg("kd") = pid.kd, py::arg("n") = pid.n,
           py::arg("b") = pid.b, py::arg("c") = pid.c, py::arg("u_min") = pid.u_min, py::arg("u_max") = pid.u_max,
           py::arg("setpoint") = pid.setpoint, py::arg("setpoint_input") = pid.setpoint_input,
           py::arg("sample_time") = py::none(), py::arg("input") = pid.measurement_port,
           py::arg("output") = pid.output_port, py::arg("name") = "pid", py::arg("u_offset") = pid.u_offset)
      .def_property_readonly(
          "parameters",
          [](const bl::Pid& b) {
            const bl::PidOptions& o = b.options();
            py::dict d;
            d["kp"] = o.kp; d["ki"] = o.ki; d["kd"] = o.kd; d["n"] = o.n; d["b"] = o.b; d["c"] = o.c;
            d["u_min"] = o.u_min; d["u_max"] = o.u_max; d["setpoint"] = o.setpoint;
            d["setpoint_input"] = o.setpoint_input; d["u_offset"] = o.u_offset;
            return d;
          },
          kParametersDoc);

  NativeClass<bl::StateFeedback>(m, "StateFeedback",
                                 "State feedback u = u_op + nbar*r - K (x - x_op): about an operating point "
                                 "(x_op, u_op); u = nbar*r - K x without one.\n\n"
                                 "Ports: one width-1 input per name in `states` (default 'x' m, 'x_dot' m/s, "
                                 "'phi' rad, 'phi_dot' rad/s, in the order of k), plus 'reference' (width 1) "
                                 "when reference_input=True; output `output` (width 1, default 'force', N). "
                                 "Direct feedthrough.\n"
                                 "Parameters: k: one gain per state; nbar: reference gain; reference: r "
                                 "unless reference_input; sample_time: period in s (None: every base step); x_op: "
                                 "the operating state, one value per state (None: zeros); u_op: the input "
                                 "there (the output's unit).")
      .def(py::init([](std::vector<double> k, double nbar, double reference, bool reference_input,
                       std::vector<std::string> states, std::optional<double> sample_time, const std::string& output,
                       const std::string& name, std::optional<std::vector<double>> x_op, double u_op) {
             bl::StateFeedbackOptions o;
             o.k = std::move(k);
             o.nbar = nbar;
             o.reference = reference;
             o.reference_input = reference_input;
             o.state_ports = std::move(states);
             o.sample_period = period_of(sample_time);
             o.output_port = output;
             if (x_op) o.x_op = std::move(*x_op);
             o.u_op = u_op;
             return std::make_shared<bl::StateFeedback>(std::move(o), name);
           }),
           // Every default is the C++ block's (bb::blocks::StateFeedbackOptions{}).
           py::arg("k"), py::arg("nbar") = feedback.nbar, py::arg("reference") = feedback.reference,
           py::arg("reference_input") = feedback.reference_input, py::arg("states") = feedback.state_ports,
           py::arg("sample_time") = py::none(), py::arg("output") = feedback.output_port,
           py::arg("name") = "state_feedback", py::arg("x_op") = py::none(), py::arg("u_op") = feedback.u_op)
      .def_property_readonly(
          "parameters",
          [](const bl::StateFeedback& b) {
            const bl::StateFeedbackOptions& o = b.options();
            py::dict d;
            d["k"] = o.k; d["nbar"] = o.nbar; d["reference"] = o.reference;
            d["reference_input"] = o.reference_input; d["x_op"] = o.x_op; d["u_op"] = o.u_op;
            return d;
          },
          kParametersDoc);

  NativeClass<bl::LowPass>(m, "LowPass",
                           "First-order low-pass 1/(tau s + 1), tau = 1/(2 pi cutoff_hz), exact (ZOH) "
                           "discretization; not direct feedthrough (it breaks algebraic loops).\n\n"
                           "Ports: input `input` (default 'u') -> output `output` (default 'y'), both of "
                           "width `width`, the input's units.\n"
                           "Parameters: cutoff_hz: -3 dB frequency, Hz; initial: the output before the first "
                           "hit; sample_time: period in s (None: every base step).")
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
           // Every default is the C++ block's (bb::blocks::LowPassOptions{}).
           py::arg("cutoff_hz"), py::arg("width") = low_pass.width, py::arg("initial") = low_pass.initial,
           py::arg("sample_time") = py::none(), py::arg("input") = low_pass.input_port,
           py::arg("output") = low_pass.output_port, py::arg("name") = "low_pass")
      .def_property_readonly(
          "parameters",
          [](const bl::LowPass& b) {
            const bl::LowPassOptions& o = b.options();
            py::dict d;
            d["cutoff_hz"] = o.cutoff_hz; d["width"] = o.width; d["initial"] = o.initial;
            return d;
          },
          kParametersDoc);

  NativeClass<bl::RateLimiter>(m, "RateLimiter",
                               "Rate limiter, sample-time based (Simulink's Rate Limiter): y[k] = y[k-1] + "
                               "clamp(u[k] - y[k-1], -falling*Ts, rising*Ts), element-wise, Ts the block's period. "
                               "Direct feedthrough.\n\n"
                               "Ports: input `input` (default 'u') -> output `output` (default 'y'), both of "
                               "width `width`, the input's units.\n"
                               "Parameters: rising, falling: the largest rise and fall per second, both > 0 "
                               "(falling is the fall's magnitude; Simulink writes it negative), units/s, tunable; "
                               "initial: the output before the first hit (y[-1]); sample_time: period in s "
                               "(None: every base step).")
      .def(py::init([](Num rising, Num falling, Int width, Num initial, std::optional<double> sample_time,
                       Str input, Str output, Str name) {
             constexpr const char* owner = "RateLimiter";
             bl::RateLimiterOptions o;
             o.rising = number(owner, "rising", rising);
             o.falling = number(owner, "falling", falling);
             o.width = port_width(owner, width);
             o.initial = number(owner, "initial", initial);
             o.sample_period = period_of(sample_time);
             o.input_port = text(owner, "input", input);
             o.output_port = text(owner, "output", output);
             return std::make_shared<bl::RateLimiter>(o, text(owner, "name", name));
           }),
           // Every default is the C++ block's (bb::blocks::RateLimiterOptions{}).
           py::arg("rising"), py::arg("falling"), py::arg("width") = rate_limiter.width,
           py::arg("initial") = rate_limiter.initial, py::arg("sample_time") = py::none(),
           py::arg("input") = rate_limiter.input_port, py::arg("output") = rate_limiter.output_port,
           py::arg("name") = "rate_limiter")
      .def_property_readonly(
          "parameters",
          [](const bl::RateLimiter& b) {
            const bl::RateLimiterOptions& o = b.options();
            py::dict d;
            d["rising"] = o.rising; d["falling"] = o.falling; d["width"] = o.width; d["initial"] = o.initial;
            return d;
          },
          kParametersDoc);

  NativeClass<bl::StateSpace>(m, "StateSpace",
                              "Discrete state space x[k+1] = A x + B u, y = C x + D u, scalar named ports; "
                              "an input is direct feedthrough iff its column of D is nonzero.\n\n"
                              "Ports: one width-1 input per name in `inputs` (u, in order) and one width-1 "
                              "output per name in `outputs` (y, in order).\n"
                              "Parameters: A (n x n), B (n x m), C (p x n), D (p x m) as nested lists; x0: "
                              "initial state (None: zeros); sample_time: period in s (None: every base "
                              "step); offset: a constant added to the update, x[k+1] = A x + B u + offset "
                              "(None: none; an observer about an operating point). Discretize continuous systems first (blockbridge.models does).")
      .def(py::init([](std::vector<std::vector<double>> a, std::vector<std::vector<double>> b,
                       std::vector<std::vector<double>> c, std::vector<std::vector<double>> d,
                       std::vector<std::string> inputs, std::vector<std::string> outputs,
                       std::optional<std::vector<double>> x0, std::optional<double> sample_time,
                       const std::string& name, std::optional<std::vector<double>> offset) {
             bl::StateSpaceOptions o{std::move(a), std::move(b), std::move(c), std::move(d),
                                     x0.value_or(std::vector<double>{}), std::move(inputs), std::move(outputs),
                                     period_of(sample_time), offset.value_or(std::vector<double>{})};
             return std::make_shared<bl::StateSpace>(std::move(o), name);
           }),
           py::arg("A"), py::arg("B"), py::arg("C"), py::arg("D"), py::arg("inputs"), py::arg("outputs"),
           py::arg("x0") = py::none(), py::arg("sample_time") = py::none(), py::arg("name") = "state_space",
           py::arg("offset") = py::none())
      .def_property_readonly(
          "parameters",
          [](const bl::StateSpace& b) {
            py::dict d;  // row-major flat matrices
            d["A"] = b.a(); d["B"] = b.b(); d["C"] = b.c(); d["D"] = b.d();
            d["x0"] = b.initial_state(); d["offset"] = b.offset();
            return d;
          },
          kParametersDoc);

  NativeClass<bl::Saturation>(m, "Saturation",
                              "y = clamp(u, lower, upper), element-wise.\n\n"
                              "Ports: input 'u' -> output 'y', both of width `width`. Direct feedthrough.")
      .def(py::init([](Num lower, Num upper, Int width, Str name) {
             return std::make_shared<bl::Saturation>(number("Saturation", "lower", lower),
                                                     number("Saturation", "upper", upper),
                                                     port_width("Saturation", width), text("Saturation", "name", name));
           }),
           py::arg("lower"), py::arg("upper"), py::arg("width") = 1, py::arg("name") = "saturation")
      .def_property_readonly(
          "parameters",
          [](const bl::Saturation& b) {
            py::dict d;
            d["lower"] = b.lower(); d["upper"] = b.upper();
            return d;
          },
          kParametersDoc);
  NativeClass<bl::Gain>(m, "Gain",
                        "y = k u, element-wise.\n\nPorts: input 'u' -> output 'y', both of width `width`. "
                        "Direct feedthrough.")
      .def(py::init([](Num k, Int width, Str name) {
             return std::make_shared<bl::Gain>(number("Gain", "k", k), port_width("Gain", width),
                                               text("Gain", "name", name));
           }),
           py::arg("k"), py::arg("width") = 1, py::arg("name") = "gain")
      .def_property_readonly(
          "parameters",
          [](const bl::Gain& b) {
            py::dict d;
            d["k"] = b.k();
            return d;
          },
          kParametersDoc);
  NativeClass<bl::Sum>(m, "Sum",
                       "y = sum of signs[i] * in<i>, signs a string of '+' and '-' like '+-'.\n\n"
                       "Ports: inputs 'in0', 'in1', ... (one per sign) -> output 'y', all of width `width`. "
                       "Direct feedthrough.")
      .def(py::init([](Str signs, Int width, Str name) {
             return std::make_shared<bl::Sum>(text("Sum", "signs", signs), port_width("Sum", width),
                                              text("Sum", "name", name));
           }),
           py::arg("signs"), py::arg("width") = 1, py::arg("name") = "sum")
      .def_property_readonly(
          "parameters",
          [](const bl::Sum& b) {
            py::dict d;
            d["signs"] = b.signs();
            return d;
          },
          kParametersDoc);
  NativeClass<bl::Constant>(m, "Constant",
                            "y = value, always.\n\nPorts: output 'y', of width len(value); no inputs.")
      .def(py::init([](Loose<AsFloats> value, Str name) {
             return std::make_shared<bl::Constant>(to_numbers("Constant", "value", value.object),
                                                   text("Constant", "name", name));
           }),
           py::arg("value"), py::arg("name") = "constant")
      .def_property_readonly(
          "parameters",
          [](const bl::Constant& b) {
            py::dict d;
            d["value"] = b.value();
            return d;
          },
          kParametersDoc);
  NativeClass<bl::Step>(m, "Step",
                        "y = initial before `time` (s), final from `time` on.\n\n"
                        "Ports: output 'y' (width 1); no inputs. Evaluated every base step.")
      .def(py::init([](Num time, Num initial, Num final_value, Str name) {
             return std::make_shared<bl::Step>(number("Step", "time", time), number("Step", "initial", initial),
                                               number("Step", "final", final_value), text("Step", "name", name));
           }),
           py::arg("time"), py::arg("initial") = 0.0, py::arg("final") = 1.0, py::arg("name") = "step");
  NativeClass<bl::Pulse>(m, "Pulse",
                         "y = amplitude during [delay + j period, delay + j period + width) for j = 0, 1, "
                         "...; else 0. period, width and delay in s.\n\n"
                         "Ports: output 'y' (width 1); no inputs. Evaluated every base step.")
      .def(py::init([](Num amplitude, Num period, Num width, Num delay, Str name) {
             return std::make_shared<bl::Pulse>(number("Pulse", "amplitude", amplitude),
                                                number("Pulse", "period", period), number("Pulse", "width", width),
                                                number("Pulse", "delay", delay), text("Pulse", "name", name));
           }),
           py::arg("amplitude"), py::arg("period"), py::arg("width"), py::arg("delay") = 0.0,
           py::arg("name") = "pulse");
  NativeClass<bl::Sine>(m, "Sine",
                        "y = bias + amplitude sin(2 pi frequency_hz t + phase), phase in rad.\n\n"
                        "Ports: output 'y' (width 1); no inputs. Evaluated every base step.")
      .def(py::init([](Num amplitude, Num frequency_hz, Num phase, Num bias, Str name) {
             return std::make_shared<bl::Sine>(number("Sine", "amplitude", amplitude),
                                               number("Sine", "frequency_hz", frequency_hz),
                                               number("Sine", "phase", phase), number("Sine", "bias", bias),
                                               text("Sine", "name", name));
           }),
           py::arg("amplitude"), py::arg("frequency_hz"), py::arg("phase") = 0.0, py::arg("bias") = 0.0,
           py::arg("name") = "sine");
}

}  // namespace bbpy
