// Signal sources: functions of time with no inputs, evaluated every base step.
#pragma once

#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bb::blocks {

// Output port "y" of the given width.
class Constant : public Block {
 public:
  explicit Constant(std::vector<double> value, std::string name = "constant");
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  const std::vector<double>& value() const { return value_; }

 private:
  std::vector<double> value_;
};

// y = initial for t < time, final for t >= time.
class Step : public Block {
 public:
  Step(double time, double initial, double final_value, std::string name = "step");
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;

 private:
  double time_, initial_, final_;
};

// y = amplitude during [delay + j*period, delay + j*period + width), else 0.
class Pulse : public Block {
 public:
  Pulse(double amplitude, double period, double width, double delay = 0.0, std::string name = "pulse");
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;

 private:
  double amplitude_, period_, width_, delay_;
};

// y = bias + amplitude * sin(2 pi frequency t + phase).
class Sine : public Block {
 public:
  Sine(double amplitude, double frequency_hz, double phase = 0.0, double bias = 0.0,
       std::string name = "sine");
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;

 private:
  double amplitude_, omega_, phase_, bias_;
};

}  // namespace bb::blocks
