#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "bb/block_api/engine.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/blocks/gain.hpp"
#include "bb/blocks/low_pass.hpp"
#include "bb/blocks/pid.hpp"
#include "bb/blocks/rate_limiter.hpp"
#include "bb/blocks/saturation.hpp"
#include "bb/blocks/sources.hpp"
#include "bb/blocks/state_feedback.hpp"
#include "bb/blocks/sum.hpp"

using namespace bb::blocks;

namespace {
// y = f(t): drives a block under test with a signal known in closed form.
class FunctionSource : public bb::Block {
 public:
  FunctionSource(std::string name, std::function<double(double)> f) : bb::Block(std::move(name)), f_(std::move(f)) {
    declare_output("y", 1);
  }
  void outputs(bb::Context& ctx, const bb::Inputs&, const bb::Outputs& y) override { y[0][0] = f_(ctx.time()); }

 private:
  std::function<double(double)> f_;
};

// Runs source -> block(in) and returns block's output `out` per step.
std::vector<double> respond(std::function<double(double)> f, std::shared_ptr<bb::Block> block,
                            const std::string& in, const std::string& out, double dt, std::int64_t steps) {
  bb::Diagram d;
  auto& src = d.emplace<FunctionSource>("src", std::move(f));
  d.add(block);
  d.connect(src, "y", *block, in);
  bb::Engine engine(d, {dt});
  engine.log_output(*block, out, "out");
  engine.run_steps(steps);
  return engine.log().column("out");
}

PidOptions pid_options(double kp, double ki, double kd) {
  PidOptions o;
  o.kp = kp;
  o.ki = ki;
  o.kd = kd;
  return o;
}
}  // namespace

TEST(LowPass, StepResponseIsTheExactContinuousResponseAtTheSamples) {
  const double fc = 5.0, dt = 1e-3, tau = 1.0 / (2.0 * M_PI * fc);
  LowPassOptions o;
  o.cutoff_hz = fc;
  const auto y = respond([](double) { return 1.0; }, std::make_shared<LowPass>(o), "u", "y", dt, 500);
  for (std::size_t k = 0; k < y.size(); ++k) {
    EXPECT_NEAR(y[k], 1.0 - std::exp(-static_cast<double>(k) * dt / tau), 1e-12) << k;
  }
}

TEST(LowPass, DiscretizesAtItsOwnSamplePeriod) {
  const double fc = 2.0, dt = 1e-3, ts = 0.01, tau = 1.0 / (2.0 * M_PI * fc);
  LowPassOptions o;
  o.cutoff_hz = fc;
  o.sample_period = ts;
  const auto y = respond([](double) { return 1.0; }, std::make_shared<LowPass>(o), "u", "y", dt, 101);
  EXPECT_NEAR(y[100], 1.0 - std::exp(-1.0 * (100 * dt) / tau * 1.0), 1e-12);
  EXPECT_EQ(y[15], y[10]);  // held between hits
}

namespace {
// The rate limiter's difference equation, computed here from its definition:
// y[k] = y[k-1] + min(max(u[k] - y[k-1], -falling Ts), rising Ts), y[-1] = initial.
std::vector<double> rate_limited(const std::vector<double>& u, double rising, double falling, double ts,
                                 double initial) {
  std::vector<double> y;
  double prev = initial;
  for (double uk : u) {
    prev = prev + std::min(std::max(uk - prev, -falling * ts), rising * ts);
    y.push_back(prev);
  }
  return y;
}
}  // namespace

TEST(RateLimiter, FollowsItsDifferenceEquationEveryBaseStep) {
  const double dt = 1e-2;
  RateLimiterOptions o;
  o.rising = 2.0;
  o.falling = 5.0;
  o.initial = 0.25;
  // A step up, a step down and a slow sine the limiter passes unchanged.
  auto f = [](double t) { return t < 1.0 ? 1.0 : (t < 2.0 ? -1.0 : 0.1 * std::sin(3.0 * t)); };
  const std::int64_t steps = 300;
  const auto y = respond(f, std::make_shared<RateLimiter>(o), "u", "y", dt, steps);
  std::vector<double> u;
  for (std::int64_t k = 0; k < steps; ++k) u.push_back(f(static_cast<double>(k) * dt));
  const auto ref = rate_limited(u, 2.0, 5.0, dt, 0.25);
  ASSERT_EQ(y.size(), ref.size());
  for (std::size_t k = 0; k < y.size(); ++k) EXPECT_NEAR(y[k], ref[k], 1e-12) << k;
  EXPECT_NEAR(y[0], 0.25 + 2.0 * dt, 1e-15);    // rising from the initial output at the first hit
  EXPECT_NEAR(y[110] - y[109], -5.0 * dt, 1e-12);  // falling at its slope (1 to -1 takes 40 hits)
  EXPECT_NEAR(y[299], u[299], 1e-12);           // the slow sine passes
}

TEST(RateLimiter, LimitsPerHitOfItsOwnSamplePeriod) {
  const double dt = 1e-3, ts = 0.01;
  RateLimiterOptions o;
  o.rising = 1.0;
  o.falling = 1.0;
  o.sample_period = ts;
  const auto y = respond([](double) { return 1.0; }, std::make_shared<RateLimiter>(o), "u", "y", dt, 101);
  EXPECT_NEAR(y[0], 1.0 * ts, 1e-15);  // one hit's step, not one base step's
  EXPECT_EQ(y[15], y[10]);             // held between hits
  EXPECT_NEAR(y[100], 11.0 * ts, 1e-12);  // hits at k = 0, 10, ..., 100
}

TEST(RateLimiter, TunedSlopesTakeEffectAtTheNextHit) {
  RateLimiterOptions o;
  o.rising = 1.0;
  o.falling = 1.0;
  o.width = 2;
  auto rl = std::make_shared<RateLimiter>(o);
  bb::Diagram d;
  auto& src = d.emplace<Constant>(std::vector<double>{10.0, -10.0}, "src");
  d.add(rl);
  d.connect(src, "y", *rl, "u");
  bb::Engine engine(d, {0.1});
  engine.log_output(*rl, "y", "y");
  engine.run_steps(2);
  rl->tune("rising", 3.0);
  rl->tune("falling", 0.5);
  EXPECT_EQ(rl->tunable_value("rising"), 3.0);
  engine.run_steps(1, nullptr, /*resume=*/true);  // the held update of step 1 uses step 1's slopes
  const auto y0 = engine.log().column("y", 0);
  const auto y1 = engine.log().column("y", 1);
  ASSERT_EQ(y0.size(), 1u);  // the resumed run's row: step 2
  EXPECT_NEAR(y0[0], 0.2 + 0.3, 1e-12);
  EXPECT_NEAR(y1[0], -0.2 - 0.05, 1e-12);
  EXPECT_THROW(rl->tune("rising", 0.0), bb::ParameterError);
  EXPECT_THROW(rl->tune("initial", 1.0), bb::ParameterError);
}

TEST(Pid, ProportionalActsOnTheError) {
  auto o = pid_options(3.0, 0.0, 0.0);
  o.setpoint = 1.0;
  const auto u = respond([](double t) { return t; }, std::make_shared<Pid>(o), "phi", "force", 0.1, 5);
  for (std::size_t k = 0; k < u.size(); ++k) EXPECT_NEAR(u[k], 3.0 * (1.0 - 0.1 * static_cast<double>(k)), 1e-12);
}

TEST(Pid, IntegralOfAConstantErrorIsKiTimesTime) {
  const auto u = respond([](double) { return -2.0; }, std::make_shared<Pid>(pid_options(0, 0.5, 0)),
                         "phi", "force", 1e-3, 1001);
  // Forward Euler: u[k] = ki * e * k * Ts.
  EXPECT_NEAR(u[1000], 0.5 * 2.0 * 1.0, 1e-9);
  EXPECT_NEAR(u[0], 0.0, 1e-15);
}

TEST(Pid, FilteredDerivativeOfARampApproachesTheContinuousFilter) {
  // e = t: the continuous kd*n*s/(s+n) gives kd*(1 - exp(-n t)).
  const double kd = 2.0, n = 50.0, dt = 1e-4;
  auto o = pid_options(0, 0, kd);
  o.n = n;
  const auto u = respond([](double t) { return -t; }, std::make_shared<Pid>(o), "phi", "force", dt, 5001);
  for (std::size_t k : {100u, 500u, 2000u, 5000u}) {
    const double t = static_cast<double>(k) * dt;
    EXPECT_NEAR(u[k], kd * (1.0 - std::exp(-n * t)), 0.01 * kd) << "t=" << t;
  }
  EXPECT_EQ(u[0], 0.0);  // no derivative kick on the first hit
}

TEST(Pid, ClampingStopsTheIntegratorWhileSaturated) {
  auto o = pid_options(0.0, 1.0, 0.0);
  o.u_min = -1.0;
  o.u_max = 1.0;
  // e = +10 for 1 s, then e = -0.1.
  const auto u = respond([](double t) { return t < 1.0 ? -10.0 : 0.1; }, std::make_shared<Pid>(o), "phi",
                         "force", 1e-3, 1201);
  EXPECT_EQ(u[999], 1.0);
  // The integrator froze within one step (0.01) of the limit, so once e < 0
  // the output leaves the limit within 0.1 s; wound up to ~10 it would stay
  // there for ~90 s.
  const double frozen = u[1150] + 1e-4 * 150;
  EXPECT_GE(frozen, 1.0 - 1e-9);
  EXPECT_LE(frozen, 1.01 + 1e-9);
  EXPECT_LT(u[1150], 1.0);
}

TEST(Pid, SetpointInputAndOutputLimits) {
  auto o = pid_options(10.0, 0.0, 0.0);
  o.setpoint_input = true;
  o.u_max = 5.0;
  o.u_min = -5.0;
  bb::Diagram d;
  auto& r = d.emplace<Step>(0.2, 0.0, 1.0, "r");
  auto& y = d.emplace<Constant>(std::vector<double>{0.3}, "y");
  auto& pid = d.emplace<Pid>(o);
  d.connect(r, "y", pid, "setpoint");
  d.connect(y, "y", pid, "phi");
  bb::Engine engine(d, {0.1});
  engine.log_output(pid, "force");
  engine.run_steps(4);
  EXPECT_EQ(engine.log().column("pid.force"), (std::vector<double>{-3.0, -3.0, 5.0, 5.0}));
}

// A setpoint step r: 0 -> 1 at t = 0.2 s with y held at 0.3, through the 2-DOF PID.
std::vector<double> pid_setpoint_step(double b, double c) {
  auto o = pid_options(2.0, 0.0, 0.5);
  o.n = 20.0;
  o.b = b;
  o.c = c;
  o.setpoint_input = true;
  bb::Diagram d;
  auto& r = d.emplace<Step>(0.2, 0.0, 1.0, "r");
  auto& y = d.emplace<Constant>(std::vector<double>{0.3}, "y");
  auto& pid = d.emplace<Pid>(o);
  d.connect(r, "y", pid, "setpoint");
  d.connect(y, "y", pid, "phi");
  bb::Engine engine(d, {0.1});
  engine.log_output(pid, "force");
  engine.run_steps(6);
  return engine.log().column("pid.force");
}

TEST(Pid, SetpointWeightsFollowTheTextbookTwoDegreeOfFreedomLaw) {
  // u = kp (b r - y) + kd n s/(s+n) (c r - y): at the step (k = 2) the derivative sees a jump of c,
  // D = kd n c / (1 + n Ts) = 0.5 * 20 * c / 3, and then decays by 1 / (1 + n Ts) = 1/3 per hit.
  const double kp = 2.0, y = 0.3;
  for (const double b : {1.0, 0.5, 0.0}) {
    for (const double c : {1.0, 0.0}) {
      const auto u = pid_setpoint_step(b, c);
      const double kick = 0.5 * 20.0 * c / 3.0;
      const std::vector<double> want{-kp * y, -kp * y, kp * (b - y) + kick, kp * (b - y) + kick / 3.0,
                                     kp * (b - y) + kick / 9.0, kp * (b - y) + kick / 27.0};
      ASSERT_EQ(u.size(), want.size());
      for (std::size_t k = 0; k < u.size(); ++k) EXPECT_NEAR(u[k], want[k], 1e-12) << "b=" << b << " c=" << c << " k=" << k;
    }
  }
}

TEST(Pid, DerivativeOnMeasurementStillDifferentiatesTheMeasurement) {
  // c = 0 must not turn the derivative off: for y = -t (r = 0) it is the same as c = 1.
  const double kd = 2.0, n = 50.0, dt = 1e-3;
  auto o = pid_options(0, 0, kd);
  o.n = n;
  const auto one = respond([](double t) { return -t; }, std::make_shared<Pid>(o), "phi", "force", dt, 300);
  o.c = 0.0;
  const auto zero = respond([](double t) { return -t; }, std::make_shared<Pid>(o), "phi", "force", dt, 300);
  EXPECT_EQ(one, zero);
  EXPECT_NEAR(zero.back(), kd * (1.0 - std::exp(-n * 0.299)), 0.02 * kd);
}

TEST(Pid, IntegralActsOnTheUnweightedError) {
  // b = c = 0 with a constant setpoint: the integral still drives r - y.
  auto o = pid_options(1.0, 0.5, 1.0);
  o.b = 0.0;
  o.c = 0.0;
  o.setpoint = 1.0;
  const auto u = respond([](double) { return 0.0; }, std::make_shared<Pid>(o), "phi", "force", 1e-3, 1001);
  EXPECT_NEAR(u[1000], 0.5 * 1.0 * 1.0, 1e-9);  // ki * (r - y) * t, nothing from P or D
  EXPECT_EQ(u[0], 0.0);
}

TEST(Pid, OutputOffsetIsAddedBeforeTheLimits) {
  // u = u_offset + kp (r - y): at y = r exactly the offset; the limits clamp the sum
  auto o = pid_options(2.0, 0.0, 0.0);
  o.setpoint = 0.5;
  o.u_offset = 0.75;
  const auto at_point = respond([](double) { return 0.5; }, std::make_shared<Pid>(o), "phi", "force", 1e-3, 3);
  EXPECT_EQ(at_point, (std::vector<double>{0.75, 0.75, 0.75}));
  o.u_max = 1.0;
  const auto clamped = respond([](double) { return 0.0; }, std::make_shared<Pid>(o), "phi", "force", 1e-3, 1);
  EXPECT_EQ(clamped[0], 1.0);  // 0.75 + 2 * 0.5 = 1.75, clamped to 1
}

TEST(StateFeedback, IsNbarRMinusKx) {
  StateFeedbackOptions o;
  o.k = {1.0, -2.0};
  o.state_ports = {"a", "b"};
  o.nbar = 4.0;
  o.reference = 0.5;
  bb::Diagram d;
  auto& a = d.emplace<Constant>(std::vector<double>{3.0}, "ca");
  auto& b = d.emplace<Constant>(std::vector<double>{7.0}, "cb");
  auto& sf = d.emplace<StateFeedback>(o);
  d.connect(a, "y", sf, "a");
  d.connect(b, "y", sf, "b");
  bb::Engine engine(d, {0.1});
  engine.log_output(sf, "force");
  engine.run_steps(1);
  EXPECT_DOUBLE_EQ(engine.log().column("state_feedback.force")[0], 4.0 * 0.5 - (1.0 * 3.0 - 2.0 * 7.0));
}

TEST(StateFeedback, RegulatesToItsOperatingPoint) {
  StateFeedbackOptions o;
  o.k = {1.0, -2.0};
  o.state_ports = {"a", "b"};
  o.x_op = {3.5, 7.0};
  o.u_op = 0.25;
  bb::Diagram d;
  auto& a = d.emplace<Constant>(std::vector<double>{3.0}, "ca");
  auto& b = d.emplace<Constant>(std::vector<double>{7.0}, "cb");
  auto& sf = d.emplace<StateFeedback>(o);
  d.connect(a, "y", sf, "a");
  d.connect(b, "y", sf, "b");
  bb::Engine engine(d, {0.1});
  engine.log_output(sf, "force");
  engine.run_steps(1);
  // u = u_op - K (x - x_op): only the first state is off its operating value
  EXPECT_DOUBLE_EQ(engine.log().column("state_feedback.force")[0], 0.25 - 1.0 * (3.0 - 3.5));
  StateFeedbackOptions bad = o;
  bad.x_op = {1.0};
  try {
    StateFeedback s(bad);
    ADD_FAILURE() << "expected ParameterError mentioning 'x_op'";
  } catch (const bb::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'x_op'"), std::string::npos) << e.what();
  }
}

TEST(SimpleBlocks, SaturationGainSum) {
  bb::Diagram d;
  auto& s = d.emplace<Sine>(2.0, 1.0, 0.0, 0.0, "sine");
  auto& c = d.emplace<Constant>(std::vector<double>{0.5}, "c");
  auto& sat = d.emplace<Saturation>(-1.0, 1.5);
  auto& gain = d.emplace<Gain>(-3.0);
  auto& sum = d.emplace<Sum>("+-");
  d.connect(s, "y", sat, "u");
  d.connect(sat, "y", gain, "u");
  d.connect(gain, "y", sum, "in0");
  d.connect(c, "y", sum, "in1");
  bb::Engine engine(d, {0.05});
  engine.log_output(sum, "y");
  engine.run_steps(21);
  const auto y = engine.log().column("sum.y");
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double t = 0.05 * static_cast<double>(k);
    const double expect = -3.0 * std::clamp(2.0 * std::sin(2 * M_PI * t), -1.0, 1.5) - 0.5;
    EXPECT_NEAR(y[k], expect, 1e-12) << t;
  }
}

TEST(Sources, StepAndPulseSwitchOnTheGrid) {
  bb::Diagram d;
  auto& step = d.emplace<Step>(0.3, 1.0, -1.0, "step");
  auto& pulse = d.emplace<Pulse>(2.0, 0.4, 0.2, 0.1, "pulse");
  bb::Engine engine(d, {0.1});
  engine.log_output(step, "y");
  engine.log_output(pulse, "y");
  engine.run_steps(10);
  EXPECT_EQ(engine.log().column("step.y"), (std::vector<double>{1, 1, 1, -1, -1, -1, -1, -1, -1, -1}));
  EXPECT_EQ(engine.log().column("pulse.y"), (std::vector<double>{0, 2, 2, 0, 0, 2, 2, 0, 0, 2}));
}

TEST(BlockParameters, BadValuesNameTheParameter) {
  auto expect_msg = [](const std::function<void()>& f, const std::string& part) {
    try {
      f();
      ADD_FAILURE() << "expected ParameterError mentioning " << part;
    } catch (const bb::ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expect_msg([] { LowPassOptions o; o.cutoff_hz = 0.0; LowPass lp(o); }, "'cutoff_hz'");
  expect_msg([] { auto o = pid_options(1, 0, 1); o.n = -1; Pid p(o); }, "'n'");
  expect_msg([] { auto o = pid_options(NAN, 0, 1); Pid p(o); }, "'kp'");
  expect_msg([] { auto o = pid_options(1, 0, 1); o.c = NAN; Pid p(o); }, "'c'");
  expect_msg([] { auto o = pid_options(1, 0, 1); o.b = INFINITY; Pid p(o); }, "'b'");
  expect_msg([] { auto o = pid_options(1, 0, 0); o.u_min = 2; o.u_max = 1; Pid p(o); }, "'u_min'");
  expect_msg([] { Saturation s(1.0, -1.0); }, "'upper'");
  expect_msg([] { RateLimiterOptions o; o.rising = 0.0; RateLimiter r(o); }, "'rising'");
  expect_msg([] { RateLimiterOptions o; o.falling = -1.0; RateLimiter r(o); }, "'falling'");
  expect_msg([] { RateLimiterOptions o; o.initial = NAN; RateLimiter r(o); }, "'initial'");
  expect_msg([] { Sum s("+*"); }, "'signs'");
  expect_msg([] { StateFeedbackOptions o; o.k = {1, 2}; StateFeedback s(o); }, "'k'");
  expect_msg([] { Pulse p(1.0, 0.1, 0.2); }, "'width'");
}

// One fact each: the cart-pole loop's names are the C++ blocks' defaults,
// which bb.blocks.PID and bb.blocks.StateFeedback take theirs from.
TEST(DefaultPorts, PidAndStateFeedbackCloseTheCartPoleLoop) {
  Pid pid(PidOptions{});
  ASSERT_EQ(pid.input_ports().size(), 1u);
  EXPECT_EQ(pid.input_ports()[0].name, "phi");
  EXPECT_EQ(pid.output_ports()[0].name, "force");
  StateFeedbackOptions o;
  o.k = {1.0, 2.0, 3.0, 4.0};
  StateFeedback sf(o);
  EXPECT_EQ(sf.output_ports()[0].name, "force");
  ASSERT_EQ(sf.input_ports().size(), 4u);
  EXPECT_EQ(sf.input_ports()[2].name, "phi");
}
