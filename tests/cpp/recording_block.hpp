// A block that records every callback it receives into a shared journal.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bbtest {

struct Call {
  std::string block;
  std::string callback;
  std::int64_t step;
  double input;  // first element of the first input (0 when none)
};

using Journal = std::vector<Call>;

// Output "y" = step index * 10 + gain * input at each hit (so holds are visible).
class RecordingBlock : public bb::Block {
 public:
  struct Spec {
    // NOLINTNEXTLINE(google-explicit-constructor): brace-initialized in tests
    Spec(bool has_input_ = true, bool feedthrough_ = true, bb::SampleTime sample_time_ = {},
         std::string throw_in_ = "", std::int64_t throw_at_ = 0)
        : has_input(has_input_),
          feedthrough(feedthrough_),
          sample_time(sample_time_),
          throw_in(std::move(throw_in_)),
          throw_at(throw_at_) {}
    bool has_input;
    bool feedthrough;
    bb::SampleTime sample_time;
    std::string throw_in;   // callback name to throw from
    std::int64_t throw_at;  // step to throw at
  };

  RecordingBlock(std::string name, Journal& journal, Spec spec)
      : bb::Block(std::move(name)), journal_(journal), spec_(std::move(spec)) {
    if (spec_.has_input) declare_input("u", 1, spec_.feedthrough);
    declare_output("y", 1);
    set_sample_time(spec_.sample_time);
  }

  void initialize(bb::Context& ctx) override { record("initialize", ctx.step(), 0.0); }
  void outputs(bb::Context& ctx, const bb::Inputs& u, const bb::Outputs& y) override {
    const double in = u.size() ? u[0][0] : 0.0;
    record("outputs", ctx.step(), in);
    y[0][0] = static_cast<double>(ctx.step()) * 10.0 + in;
  }
  void update(bb::Context& ctx, const bb::Inputs& u) override {
    record("update", ctx.step(), u.size() ? u[0][0] : 0.0);
  }
  void last_step(bb::Context& ctx, const bb::Inputs& u) override {
    record("last_step", ctx.step(), u.size() ? u[0][0] : 0.0);
  }
  void terminate(bb::Context& ctx) override { record("terminate", ctx.step(), 0.0); }

 private:
  void record(const char* callback, std::int64_t step, double input) {
    journal_.push_back({name(), callback, step, input});
    if (spec_.throw_in == callback && spec_.throw_at == step) {
      throw std::runtime_error(std::string("planted failure in ") + callback);
    }
  }
  Journal& journal_;
  Spec spec_;
};

inline std::vector<std::string> callbacks_of(const Journal& j, const std::string& block) {
  std::vector<std::string> out;
  for (const Call& c : j) {
    if (c.block == block) out.push_back(c.callback + "@" + std::to_string(c.step));
  }
  return out;
}

}  // namespace bbtest
