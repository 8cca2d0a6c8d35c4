// The block contract, after Simulink's S-Function callbacks.
//
// A block declares its ports, sample time, discrete state and parameters in
// its constructor; the engine owns the signal buffers and calls
//   initialize  once before step 0, in diagram order;
//   outputs     at each sample hit, in direct-feedthrough order;
//   update      at each sample hit, after all outputs of that step;
//   terminate   once per initialized block, in reverse order, also when a
//               run stops early or a callback threw.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "bb/block_api/context.hpp"
#include "bb/block_api/sample_time.hpp"
#include "bb/block_api/span.hpp"

namespace bb {

struct InputPort {
  std::string name;
  std::size_t width;
  bool direct_feedthrough;  // read in outputs(), so it orders the diagram
};

struct OutputPort {
  std::string name;
  std::size_t width;
};

// An internal signal a block publishes for logging only (not wireable),
// e.g. the force a plant actually applied after saturation.
struct Probe {
  std::string name;
  std::vector<double> value;
};

// The block's input signals for this hit: views of the connected outputs.
class Inputs {
 public:
  Inputs() = default;
  Inputs(const Span<const double>* ports, std::size_t count) : ports_(ports), count_(count) {}
  Span<const double> operator[](std::size_t port) const { return ports_[port]; }
  std::size_t size() const { return count_; }

 private:
  const Span<const double>* ports_ = nullptr;
  std::size_t count_ = 0;
};

// The block's output buffers; they hold their values between hits.
class Outputs {
 public:
  Outputs() = default;
  Outputs(const Span<double>* ports, std::size_t count) : ports_(ports), count_(count) {}
  Span<double> operator[](std::size_t port) const { return ports_[port]; }
  std::size_t size() const { return count_; }

 private:
  const Span<double>* ports_ = nullptr;
  std::size_t count_ = 0;
};

class Block {
 public:
  explicit Block(std::string name);
  virtual ~Block() = default;
  Block(const Block&) = delete;
  Block& operator=(const Block&) = delete;

  const std::string& name() const { return name_; }
  void set_name(std::string name);

  const std::vector<InputPort>& input_ports() const { return inputs_; }
  const std::vector<OutputPort>& output_ports() const { return outputs_; }
  const std::vector<Probe>& probes() const { return probes_; }
  const SampleTime& sample_time() const { return sample_time_; }
  const std::vector<double>& initial_state() const { return initial_state_; }
  const Parameters& parameters() const { return parameters_; }

  // Port lookup by name; throws DiagramError naming the block and listing
  // the ports it has.
  std::size_t input_index(const std::string& port) const;
  std::size_t output_index(const std::string& port) const;
  std::size_t probe_index(const std::string& probe) const;

  void set_sample_time(const SampleTime& st);
  void set_parameter(const std::string& key, std::vector<double> value);

  // Tunable parameters: scalars a viewer (or a replay of its changes) may
  // set between two steps of a run, like Simulink's tunable parameters (PID
  // gains, a low-pass cutoff). tune() takes effect from the next hit on and
  // is kept after the run; it never allocates on a block's hot path. A key
  // that is not tunable, or a value the block refuses, is a ParameterError
  // naming the block and the key.
  virtual std::vector<std::string> tunable_parameters() const { return {}; }
  virtual double tunable_value(const std::string& key) const;
  virtual void tune(const std::string& key, double value);

  virtual void initialize(Context& /*ctx*/) {}
  // Called instead of initialize() when a run resumes the last one
  // (Engine::run_steps resume): the block's state stays as that run left
  // it; a block renews only what its terminate() ended (a Python block's
  // ctx) or throws if it cannot go on.
  virtual void resume(Context& /*ctx*/) {}
  virtual void outputs(Context& ctx, const Inputs& u, const Outputs& y) = 0;
  virtual void update(Context& /*ctx*/, const Inputs& /*u*/) {}
  // Called instead of update() at a run's last step (t = T, or the step a
  // stop was asked in), after every block's outputs(): no step follows, so
  // nothing may advance; a block may set what its probes show in the last
  // row (a plant: the input it would apply). A resumed run calls update()
  // for that step first.
  virtual void last_step(Context& /*ctx*/, const Inputs& /*u*/) {}
  virtual void terminate(Context& /*ctx*/) {}

 protected:
  std::size_t declare_input(std::string port, std::size_t width, bool direct_feedthrough = true);
  std::size_t declare_output(std::string port, std::size_t width);
  std::size_t declare_probe(std::string probe, std::size_t width);
  void declare_discrete_state(std::vector<double> initial);
  // The buffer behind a probe; write it in any callback.
  Span<double> probe(std::size_t index) { return {probes_[index].value.data(), probes_[index].value.size()}; }

 private:
  // Each kind's names -> index, made once a block has kIndexFrom ports and
  // probes (a multibody plant has 3 a joint): declaring and finding N ports
  // is then linear in N, not quadratic; a small block keeps none.
  static constexpr std::size_t kIndexFrom = 32;
  struct NameIndex {
    std::unordered_map<std::string, std::size_t> inputs, outputs, probes;
  };
  void index_names();

  std::string name_;
  std::vector<InputPort> inputs_;
  std::vector<OutputPort> outputs_;
  std::vector<Probe> probes_;
  std::unique_ptr<NameIndex> names_;
  SampleTime sample_time_;
  std::vector<double> initial_state_;
  Parameters parameters_;
};

}  // namespace bb
