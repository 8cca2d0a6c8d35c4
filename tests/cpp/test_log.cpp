#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/engine.hpp"
#include "bb/block_api/interrupt.hpp"
#include "bb/block_api/log.hpp"
#include "bb/block_api/parameter_error.hpp"

TEST(Log, RecordsRowsAndWritesCsvWithVectorColumns) {
  double scalar = 0.0;
  double vec[2] = {0.0, 0.0};
  bb::Log log;
  log.add_channel("s", &scalar, 1);
  log.add_channel("v", vec, 2);
  log.reserve(2);
  scalar = 1.5;
  vec[0] = 2.0;
  vec[1] = 0.1;
  log.record(0.0);
  scalar = -1.0;
  log.record(0.5);
  log.record(1.0);  // beyond capacity: dropped, never grows
  EXPECT_EQ(log.rows(), 2u);
  EXPECT_EQ(log.column("s"), (std::vector<double>{1.5, -1.0}));
  EXPECT_EQ(log.column("v", 1), (std::vector<double>{0.1, 0.1}));
  std::ostringstream csv;
  log.write_csv(csv);
  EXPECT_EQ(csv.str(), "t,s,v[0],v[1]\n0,1.5,2,0.10000000000000001\n0.5,-1,2,0.10000000000000001\n");
  EXPECT_THROW(log.column("nope"), bb::DiagramError);
  EXPECT_THROW(log.column("v", 2), bb::DiagramError);
}

TEST(Log, CheckFitsRefusesWhatReserveWouldWithoutTouchingTheLog) {
  double value[8] = {};
  bb::Log log;
  log.add_channel("v", value, 8);  // 9 doubles a row: 72 bytes
  log.reserve(2);
  value[0] = 3.0;
  log.record(0.0);
  const std::size_t too_many = static_cast<std::size_t>(bb::Log::kMaxBytes / 72.0) + 1;
  EXPECT_THROW(log.check_fits(too_many), bb::ParameterError);
  EXPECT_NO_THROW(log.check_fits(too_many - 1));
  EXPECT_EQ(log.rows(), 1u);  // the earlier run's rows are still there
  EXPECT_EQ(log.column("v"), (std::vector<double>{3.0}));
  log.set_every(2);  // decimated, the same run keeps half the rows: it fits
  EXPECT_NO_THROW(log.check_fits(too_many));
  log.set_every(1);
  EXPECT_THROW(log.reserve(too_many), bb::ParameterError);
}

namespace {
// A source whose output is a function of the step, so every row is distinct.
class Ramp : public bb::Block {
 public:
  Ramp() : bb::Block("ramp") {
    declare_output("y", 1);
    declare_output("v", 2);
  }
  void outputs(bb::Context& ctx, const bb::Inputs&, const bb::Outputs& y) override {
    const auto k = static_cast<double>(ctx.step());
    y[0][0] = 0.1 * k;
    y[1][0] = k * k;
    y[1][1] = -1.0 / (k + 1.0);
  }
  void terminate(bb::Context&) override { ++terminated; }
  int terminated = 0;
};

struct RampRun {
  bb::Diagram diagram;
  Ramp* ramp;
  std::unique_ptr<bb::Engine> engine;
  RampRun() {
    ramp = &diagram.emplace<Ramp>();
    engine = std::make_unique<bb::Engine>(diagram, bb::EngineOptions{0.5});
    engine->log_output(*ramp, "y", "y");
    engine->log_output(*ramp, "v", "v");
  }
};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("bb_test_log_" + std::to_string(::getpid()) + "_" + name))
      .string();
}
}  // namespace

TEST(Log, DecimatedRowsAreEveryNthRowOfTheFullLog) {
  RampRun full, decimated;
  full.engine->run_steps(95);
  decimated.engine->set_log_every(10);
  const bb::RunResult r = decimated.engine->run_steps(95);
  EXPECT_EQ(r.steps, 95);
  ASSERT_EQ(decimated.engine->log().rows(), 10u);  // steps 0, 10, ..., 90
  const std::size_t w = full.engine->log().row_width();
  for (std::size_t row = 0; row < 10; ++row) {
    for (std::size_t i = 0; i < w; ++i) {
      EXPECT_EQ(decimated.engine->log().data()[row * w + i], full.engine->log().data()[row * 10 * w + i]);
    }
  }
  EXPECT_THROW(decimated.engine->set_log_every(0), bb::ParameterError);
}

TEST(Log, StreamedCsvIsTheInMemoryCsvByteForByte) {
  RampRun memory, streamed;
  // Past one chunk (1 MiB of rows), so chunks are written during the run.
  const std::int64_t steps = static_cast<std::int64_t>(bb::Log::kChunkBytes / (4 * sizeof(double))) + 7;
  memory.engine->run_steps(steps);
  std::ostringstream expected;
  memory.engine->log().write_csv(expected);

  const std::string path = temp_path("stream.csv");
  bb::CsvFileSink sink(path);
  streamed.engine->set_log_sink(&sink);
  streamed.engine->run_steps(steps);
  EXPECT_EQ(streamed.engine->log().rows(), 0u);  // nothing kept in memory
  EXPECT_EQ(streamed.engine->log().total_rows(), static_cast<std::size_t>(steps));
  EXPECT_EQ(read_file(path), expected.str());
  std::remove(path.c_str());
}

TEST(Log, AStreamCutShortByAStopKeepsEveryCompletedRow) {
  RampRun run;
  const std::string path = temp_path("interrupted.csv");
  bb::CsvFileSink sink(path);
  run.engine->set_log_sink(&sink);
  run.engine->set_log_every(2);
  bb::request_interrupt();  // seen after the first step
  const bb::RunResult r = run.engine->run_steps(1000);
  bb::clear_interrupt();
  EXPECT_EQ(r.kind, bb::StopKind::Interrupted);
  EXPECT_EQ(read_file(path), "t,y,v[0],v[1]\n0,0,0,-1\n");
  std::remove(path.c_str());
}

TEST(Log, AFailedWriteEndsTheRunAsAnErrorAfterTerminate) {
  RampRun run;
  bb::CsvFileSink sink("/dev/full");
  run.engine->set_log_sink(&sink);
  try {
    run.engine->run_steps(200000);  // more than one chunk: the first write fails
    FAIL() << "a full disk went unnoticed";
  } catch (const bb::LogWriteError& e) {
    EXPECT_NE(std::string(e.what()).find("'/dev/full'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
  }
  EXPECT_EQ(run.ramp->terminated, 1);
  EXPECT_EQ(run.engine->last_result().kind, bb::StopKind::Error);
  EXPECT_LT(run.engine->last_result().steps, 200000);  // it stopped at the failed chunk

  bb::CsvFileSink nowhere("/nonexistent-dir/log.csv");
  run.engine->set_log_sink(&nowhere);
  EXPECT_THROW(run.engine->run_steps(3), bb::LogWriteError);
  EXPECT_THROW(bb::make_file_sink("log.txt"), bb::ParameterError);
}
