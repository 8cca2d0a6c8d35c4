#include <gtest/gtest.h>

#include "bb/block_api/diagram.hpp"
#include "bb/block_api/diagram_error.hpp"
#include "recording_block.hpp"

using bbtest::Journal;
using bbtest::RecordingBlock;

namespace {
// A block with one input and one output of chosen widths.
class Wide : public bb::Block {
 public:
  Wide(std::string name, std::size_t in, std::size_t out) : bb::Block(std::move(name)) {
    if (in) declare_input("u", in);
    declare_output("y", out);
  }
  void outputs(bb::Context&, const bb::Inputs&, const bb::Outputs&) override {}
};

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "<no exception>";
}
}  // namespace

TEST(Diagram, WidthMismatchNamesBothPorts) {
  bb::Diagram d;
  auto& a = d.emplace<Wide>("src", 0, 3);
  auto& b = d.emplace<Wide>("dst", 2, 1);
  const std::string msg = message_of([&] { d.connect(a, "y", b, "u"); });
  EXPECT_NE(msg.find("'src.y' has width 3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'dst.u' expects 2"), std::string::npos) << msg;
}

TEST(Diagram, UnknownPortListsThePortsThatExist) {
  bb::Diagram d;
  auto& a = d.emplace<Wide>("src", 0, 1);
  auto& b = d.emplace<Wide>("dst", 1, 1);
  const std::string msg = message_of([&] { d.connect(a, "out", b, "u"); });
  EXPECT_NE(msg.find("'src' has no output port named 'out'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'y'"), std::string::npos) << msg;
}

TEST(Diagram, UnconnectedInputIsRejected) {
  bb::Diagram d;
  d.emplace<Wide>("lonely", 1, 1);
  const std::string msg = message_of([&] { d.check_connected(); });
  EXPECT_NE(msg.find("'lonely.u' is not connected"), std::string::npos) << msg;
}

TEST(Diagram, InputTakesOneWire) {
  bb::Diagram d;
  auto& a = d.emplace<Wide>("a", 0, 1);
  auto& b = d.emplace<Wide>("b", 0, 1);
  auto& c = d.emplace<Wide>("c", 1, 1);
  d.connect(a, "y", c, "u");
  const std::string msg = message_of([&] { d.connect(b, "y", c, "u"); });
  EXPECT_NE(msg.find("already connected"), std::string::npos) << msg;
}

TEST(Diagram, BlockAddedTwiceOrNameReusedIsRejected) {
  bb::Diagram d;
  auto block = std::make_shared<Wide>("a", 0, 1);
  d.add(block);
  EXPECT_NE(message_of([&] { d.add(block); }).find("already in the diagram"), std::string::npos);
  EXPECT_NE(message_of([&] { d.emplace<Wide>("a", 0, 1); }).find("already has a block named 'a'"),
            std::string::npos);
}

TEST(Diagram, ConnectingABlockOfAnotherDiagramIsRejected) {
  bb::Diagram d1, d2;
  auto& a = d1.emplace<Wide>("a", 0, 1);
  auto& b = d2.emplace<Wide>("b", 1, 1);
  EXPECT_NE(message_of([&] { d1.connect(a, "y", b, "u"); }).find("'b' is not in this diagram"),
            std::string::npos);
}

TEST(Diagram, ExecutionOrderPutsFeedthroughSourcesFirst) {
  Journal j;
  bb::Diagram d;
  // Inserted as c, b, a with a -> b -> c all direct feedthrough.
  auto& c = d.emplace<RecordingBlock>("c", j, RecordingBlock::Spec{});
  auto& b = d.emplace<RecordingBlock>("b", j, RecordingBlock::Spec{});
  auto& a = d.emplace<RecordingBlock>("a", j, RecordingBlock::Spec{true, false});
  d.connect(a, "y", b, "u");
  d.connect(b, "y", c, "u");
  d.connect(c, "y", a, "u");  // a's input is not feedthrough: no loop
  EXPECT_EQ(d.execution_order(), (std::vector<std::size_t>{2, 1, 0}));
}

TEST(Diagram, AlgebraicLoopNamesTheBlocksInTheCycle) {
  Journal j;
  bb::Diagram d;
  auto& src = d.emplace<RecordingBlock>("source", j, RecordingBlock::Spec{false});
  auto& p = d.emplace<RecordingBlock>("p", j, RecordingBlock::Spec{});
  auto& q = d.emplace<RecordingBlock>("q", j, RecordingBlock::Spec{});
  auto& r = d.emplace<RecordingBlock>("r", j, RecordingBlock::Spec{});
  auto& tail = d.emplace<RecordingBlock>("tail", j, RecordingBlock::Spec{});
  (void)src;
  d.connect(p, "y", q, "u");
  d.connect(q, "y", r, "u");
  d.connect(r, "y", p, "u");
  d.connect(r, "y", tail, "u");
  const std::string msg = message_of([&] { d.execution_order(); });
  EXPECT_NE(msg.find("algebraic loop"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'p' -> 'q' -> 'r' -> 'p'"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("'tail'"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("'source'"), std::string::npos) << msg;
}

namespace {
// `n` outputs y0 .. y(n-1); `again`: y<again> is declared a second time.
class ManyPorts : public bb::Block {
 public:
  ManyPorts(std::size_t n, std::size_t again) : bb::Block("many") {
    for (std::size_t i = 0; i < n; ++i) declare_output("y" + std::to_string(i), 1);
    declare_probe("p", 1);
    declare_output("y" + std::to_string(again), 1);
  }
  void outputs(bb::Context&, const bb::Inputs&, const bb::Outputs&) override {}
};
}  // namespace

TEST(Block, ManyPortsAreFoundAndCheckedByNameAsFewAre) {
  // Past a few dozen ports the names are indexed (linear, not quadratic, in
  // the ports): the same errors and indices as a small block's.
  for (std::size_t n : {std::size_t{5}, std::size_t{200}}) {
    try {
      ManyPorts block(n, n - 2);
      ADD_FAILURE() << "no error for a port declared twice";
    } catch (const bb::DiagramError& e) {
      EXPECT_EQ(std::string(e.what()), "block 'many' declares output port 'y" + std::to_string(n - 2) + "' twice");
    }
    ManyPorts block(n, n);
    EXPECT_EQ(block.output_index("y" + std::to_string(n - 1)), n - 1);
    EXPECT_EQ(block.output_index("y" + std::to_string(n)), n);
    EXPECT_EQ(block.probe_index("p"), 0u);
    EXPECT_THROW(block.output_index("nope"), bb::DiagramError);
    EXPECT_THROW(block.input_index("y0"), bb::DiagramError);
  }
}
