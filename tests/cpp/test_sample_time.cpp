#include <gtest/gtest.h>

#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/sample_time.hpp"

using bb::SampleTime;

TEST(SampleTime, InheritedHitsEveryStep) {
  const bb::SampleHits h = bb::resolve_sample_time(SampleTime::inherited(), 1e-3, "b");
  for (int k = 0; k < 5; ++k) EXPECT_TRUE(h.hit(k));
}

TEST(SampleTime, PeriodAndOffsetInBaseSteps) {
  const bb::SampleHits h = bb::resolve_sample_time(SampleTime::discrete(0.005, 0.002), 1e-3, "b");
  EXPECT_EQ(h.period_steps, 5);
  EXPECT_EQ(h.offset_steps, 2);
  std::vector<int> hits;
  for (int k = 0; k < 15; ++k) {
    if (h.hit(k)) hits.push_back(k);
  }
  EXPECT_EQ(hits, (std::vector<int>{2, 7, 12}));
}

TEST(SampleTime, PeriodNotAMultipleOfBaseStepIsRejected) {
  try {
    bb::resolve_sample_time(SampleTime::discrete(0.0015), 1e-3, "ctrl");
    FAIL() << "expected DiagramError";
  } catch (const bb::DiagramError& e) {
    EXPECT_NE(std::string(e.what()).find("'ctrl'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("whole multiple"), std::string::npos) << e.what();
  }
}
