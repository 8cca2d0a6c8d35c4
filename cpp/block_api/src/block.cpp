#include "bb/block_api/block.hpp"

#include <sstream>

#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/parameter_error.hpp"

namespace bb {

namespace {
using Index = std::unordered_map<std::string, std::size_t>;

// `index`: the block's names of this kind, or nullptr (a small block: searched).
template <class Port>
std::size_t find_port(const std::vector<Port>& ports, const Index* index, const std::string& name,
                      const Block& block, const char* kind) {
  if (index != nullptr) {
    const auto found = index->find(name);
    if (found != index->end()) return found->second;
  } else {
    for (std::size_t i = 0; i < ports.size(); ++i) {
      if (ports[i].name == name) return i;
    }
  }
  std::ostringstream os;
  os << "block '" << block.name() << "' has no " << kind << " named '" << name << "' (it has:";
  if (ports.empty()) os << " none";
  for (const Port& p : ports) os << " '" << p.name << "'";
  os << ")";
  throw DiagramError(os.str());
}

template <class Port>
void require_unique(const std::vector<Port>& ports, const Index* index, const std::string& name, const Block& block,
                    const char* kind) {
  if (name.empty()) throw DiagramError("block '" + block.name() + "': " + kind + " name is empty");
  bool taken = false;
  if (index != nullptr) {
    taken = index->count(name) != 0;
  } else {
    for (const Port& p : ports) taken = taken || p.name == name;
  }
  if (taken) throw DiagramError("block '" + block.name() + "' declares " + kind + " '" + name + "' twice");
}

template <class Port>
void add_names(Index& index, const std::vector<Port>& ports) {
  for (std::size_t i = 0; i < ports.size(); ++i) index.emplace(ports[i].name, i);
}

void require_width(std::size_t width, const std::string& name, const Block& block) {
  if (width == 0) {
    throw DiagramError("block '" + block.name() + "': port '" + name + "' has width 0");
  }
}
}  // namespace

Block::Block(std::string name) : name_(std::move(name)) {
  if (name_.empty()) throw DiagramError("a block needs a non-empty name");
}

void Block::set_name(std::string name) {
  if (name.empty()) throw DiagramError("a block needs a non-empty name");
  name_ = std::move(name);
}

std::size_t Block::input_index(const std::string& port) const {
  return find_port(inputs_, names_ ? &names_->inputs : nullptr, port, *this, "input port");
}

std::size_t Block::output_index(const std::string& port) const {
  return find_port(outputs_, names_ ? &names_->outputs : nullptr, port, *this, "output port");
}

std::size_t Block::probe_index(const std::string& probe) const {
  return find_port(probes_, names_ ? &names_->probes : nullptr, probe, *this, "probe");
}

void Block::set_sample_time(const SampleTime& st) {
  if (!st.is_inherited() && !(st.offset >= 0.0 && st.offset < st.period)) {
    throw ParameterError("block '" + name_ + "'", "sample_time.offset", st.offset,
                         "0 <= offset < period");
  }
  sample_time_ = st;
}

void Block::set_parameter(const std::string& key, std::vector<double> value) {
  parameters_[key] = std::move(value);
}

namespace {
[[noreturn]] void not_tunable(const Block& block, const std::string& key) {
  std::string known;
  for (const std::string& name : block.tunable_parameters()) known += (known.empty() ? "" : ", ") + name;
  throw ParameterError("block '" + block.name() + "'", key,
                       "is not a tunable parameter (tunable: " + (known.empty() ? "none" : known) + ")");
}
}  // namespace

double Block::tunable_value(const std::string& key) const { not_tunable(*this, key); }

void Block::tune(const std::string& key, double /*value*/) { not_tunable(*this, key); }

void Block::index_names() {
  if (names_ || inputs_.size() + outputs_.size() + probes_.size() < kIndexFrom) return;
  names_ = std::make_unique<NameIndex>();
  add_names(names_->inputs, inputs_);
  add_names(names_->outputs, outputs_);
  add_names(names_->probes, probes_);
}

std::size_t Block::declare_input(std::string port, std::size_t width, bool direct_feedthrough) {
  require_unique(inputs_, names_ ? &names_->inputs : nullptr, port, *this, "input port");
  require_width(width, port, *this);
  if (names_) names_->inputs.emplace(port, inputs_.size());
  inputs_.push_back({std::move(port), width, direct_feedthrough});
  index_names();
  return inputs_.size() - 1;
}

std::size_t Block::declare_output(std::string port, std::size_t width) {
  require_unique(outputs_, names_ ? &names_->outputs : nullptr, port, *this, "output port");
  require_width(width, port, *this);
  if (names_) names_->outputs.emplace(port, outputs_.size());
  outputs_.push_back({std::move(port), width});
  index_names();
  return outputs_.size() - 1;
}

std::size_t Block::declare_probe(std::string probe, std::size_t width) {
  require_unique(probes_, names_ ? &names_->probes : nullptr, probe, *this, "probe");
  require_width(width, probe, *this);
  if (names_) names_->probes.emplace(probe, probes_.size());
  probes_.push_back({std::move(probe), std::vector<double>(width, 0.0)});
  index_names();
  return probes_.size() - 1;
}

void Block::declare_discrete_state(std::vector<double> initial) { initial_state_ = std::move(initial); }

}  // namespace bb
