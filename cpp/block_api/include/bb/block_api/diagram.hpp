// A diagram: blocks and the wires from output ports to input ports.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bb {

struct Connection {
  std::size_t src_block;
  std::size_t src_port;
  std::size_t dst_block;
  std::size_t dst_port;
};

class Diagram {
 public:
  // Adds a block; a block (or a block name) may appear once.
  Block& add(std::shared_ptr<Block> block);

  template <class B, class... Args>
  B& emplace(Args&&... args) {
    auto block = std::make_shared<B>(std::forward<Args>(args)...);
    B& ref = *block;
    add(std::move(block));
    return ref;
  }

  // Wires src.out -> dst.in. Widths must match; an input takes one wire.
  void connect(const Block& src, const std::string& out, const Block& dst, const std::string& in);
  void connect(const Block& src, std::size_t out, const Block& dst, std::size_t in);

  const std::vector<std::shared_ptr<Block>>& blocks() const { return blocks_; }
  const std::vector<Connection>& connections() const { return connections_; }
  std::size_t index_of(const Block& block) const;  // throws if not in this diagram
  bool contains(const Block& block) const;
  Block* find(const std::string& name) const;

  // Throws DiagramError for any unconnected input (naming block and port).
  void check_connected() const;
  // Block indices with every direct-feedthrough source before its reader;
  // ties keep insertion order. Throws DiagramError naming the blocks of an
  // algebraic loop.
  std::vector<std::size_t> execution_order() const;

 private:
  std::vector<std::shared_ptr<Block>> blocks_;
  std::vector<Connection> connections_;
};

}  // namespace bb
