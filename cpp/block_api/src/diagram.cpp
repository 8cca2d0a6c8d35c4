#include "bb/block_api/diagram.hpp"

#include <algorithm>
#include <sstream>

#include "bb/block_api/diagram_error.hpp"

namespace bb {

Block& Diagram::add(std::shared_ptr<Block> block) {
  if (!block) throw DiagramError("cannot add a null block");
  if (contains(*block)) throw DiagramError("block '" + block->name() + "' is already in the diagram");
  if (find(block->name()) != nullptr) {
    throw DiagramError("the diagram already has a block named '" + block->name() +
                       "'; give each block a unique name");
  }
  blocks_.push_back(std::move(block));
  return *blocks_.back();
}

bool Diagram::contains(const Block& block) const {
  return std::any_of(blocks_.begin(), blocks_.end(),
                     [&](const std::shared_ptr<Block>& b) { return b.get() == &block; });
}

Block* Diagram::find(const std::string& name) const {
  for (const auto& b : blocks_) {
    if (b->name() == name) return b.get();
  }
  return nullptr;
}

std::size_t Diagram::index_of(const Block& block) const {
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (blocks_[i].get() == &block) return i;
  }
  throw DiagramError("block '" + block.name() + "' is not in this diagram (add it first)");
}

void Diagram::connect(const Block& src, const std::string& out, const Block& dst, const std::string& in) {
  connect(src, src.output_index(out), dst, dst.input_index(in));
}

void Diagram::connect(const Block& src, std::size_t out, const Block& dst, std::size_t in) {
  const std::size_t s = index_of(src);
  const std::size_t d = index_of(dst);
  if (out >= src.output_ports().size()) {
    throw DiagramError("block '" + src.name() + "' has no output port #" + std::to_string(out));
  }
  if (in >= dst.input_ports().size()) {
    throw DiagramError("block '" + dst.name() + "' has no input port #" + std::to_string(in));
  }
  const OutputPort& op = src.output_ports()[out];
  const InputPort& ip = dst.input_ports()[in];
  if (op.width != ip.width) {
    std::ostringstream os;
    os << "width mismatch: '" << src.name() << "." << op.name << "' has width " << op.width
       << " but '" << dst.name() << "." << ip.name << "' expects " << ip.width;
    throw DiagramError(os.str());
  }
  for (const Connection& c : connections_) {
    if (c.dst_block == d && c.dst_port == in) {
      throw DiagramError("input '" + dst.name() + "." + ip.name + "' is already connected (to '" +
                         blocks_[c.src_block]->name() + "." +
                         blocks_[c.src_block]->output_ports()[c.src_port].name + "')");
    }
  }
  connections_.push_back({s, out, d, in});
}

void Diagram::check_connected() const {
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    const auto& inputs = blocks_[b]->input_ports();
    for (std::size_t p = 0; p < inputs.size(); ++p) {
      const bool wired = std::any_of(connections_.begin(), connections_.end(), [&](const Connection& c) {
        return c.dst_block == b && c.dst_port == p;
      });
      if (!wired) {
        throw DiagramError("input '" + blocks_[b]->name() + "." + inputs[p].name +
                           "' is not connected");
      }
    }
  }
}

std::vector<std::size_t> Diagram::execution_order() const {
  // Kahn's algorithm over direct-feedthrough edges, always taking the
  // lowest-index ready block so the order is deterministic.
  const std::size_t n = blocks_.size();
  std::vector<std::vector<std::size_t>> readers(n);
  std::vector<std::size_t> pending(n, 0);
  for (const Connection& c : connections_) {
    if (blocks_[c.dst_block]->input_ports()[c.dst_port].direct_feedthrough) {
      readers[c.src_block].push_back(c.dst_block);
      ++pending[c.dst_block];
    }
  }
  std::vector<std::size_t> order;
  std::vector<bool> placed(n, false);
  while (order.size() < n) {
    std::size_t next = n;
    for (std::size_t i = 0; i < n; ++i) {
      if (!placed[i] && pending[i] == 0) {
        next = i;
        break;
      }
    }
    if (next == n) break;  // only blocks on or behind a cycle remain
    placed[next] = true;
    order.push_back(next);
    for (std::size_t r : readers[next]) --pending[r];
  }
  if (order.size() == n) return order;

  // Walk back along feedthrough edges from an unplaced block until a block
  // repeats: that walk's tail is one cycle.
  std::vector<std::size_t> walk;
  std::vector<int> seen_at(n, -1);
  std::size_t cur = 0;
  while (placed[cur]) ++cur;
  while (seen_at[cur] < 0) {
    seen_at[cur] = static_cast<int>(walk.size());
    walk.push_back(cur);
    for (const Connection& c : connections_) {
      if (c.dst_block == cur && !placed[c.src_block] &&
          blocks_[cur]->input_ports()[c.dst_port].direct_feedthrough) {
        cur = c.src_block;
        break;
      }
    }
  }
  std::vector<std::size_t> cycle(walk.begin() + seen_at[cur], walk.end());
  std::reverse(cycle.begin(), cycle.end());  // now in data-flow order
  std::rotate(cycle.begin(), std::min_element(cycle.begin(), cycle.end()), cycle.end());
  std::ostringstream os;
  os << "algebraic loop: direct-feedthrough cycle through blocks ";
  for (std::size_t i = 0; i < cycle.size(); ++i) os << "'" << blocks_[cycle[i]]->name() << "' -> ";
  os << "'" << blocks_[cycle.front()]->name() << "'; break it with a block that has no direct "
     << "feedthrough (e.g. a delay or a plant)";
  throw DiagramError(os.str());
}

}  // namespace bb
