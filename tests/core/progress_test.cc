// The progress bar's text (core/progress.h): the fraction, the counts and the rate-based ETA.
#include "epinet/core/progress.h"

#include <gtest/gtest.h>

namespace {

using epinet::ProgressBar;

TEST(Progress, LineHasCountsElapsedAndRateBasedEta) {
  // 3 of 12 runs in 6 s: 2 s a run, 9 left, ETA 18 s.
  EXPECT_EQ(ProgressBar::Line("reproduce", 3, 12, "runs", 6.0, "gap"),
            "reproduce [######..................]  25% 3/12 runs, 6 s elapsed, ETA 18 s  gap");
  // Nothing done yet: no rate, no ETA.
  EXPECT_EQ(ProgressBar::Line("render", 0, 240, "frames", 0.5, ""),
            "render [........................]   0% 0/240 frames, 0 s elapsed, ETA ?");
  EXPECT_EQ(ProgressBar::Line("gap", 484, 484, "episodes", 100.0, ""),
            "gap [########################] 100% 484/484 episodes, 1.7 min elapsed, ETA 0 s");
  // 1 of 100 in 60 s: 99 min left.
  EXPECT_EQ(ProgressBar::Line("x", 1, 100, "runs", 60.0, ""),
            "x [........................]   1% 1/100 runs, 60 s elapsed, ETA 1.6 h");
}

TEST(Progress, FormatSeconds) {
  EXPECT_EQ(ProgressBar::FormatSeconds(0.4), "0 s");
  EXPECT_EQ(ProgressBar::FormatSeconds(89.4), "89 s");
  EXPECT_EQ(ProgressBar::FormatSeconds(90), "1.5 min");
  EXPECT_EQ(ProgressBar::FormatSeconds(5400), "1.5 h");
  EXPECT_EQ(ProgressBar::FormatSeconds(-1), "?");
}

TEST(Progress, DisabledBarDrawsNothing) {
  ProgressBar bar("quiet", 10, "steps", /*enabled=*/false);
  EXPECT_FALSE(bar.active());
  testing::internal::CaptureStderr();
  bar.Update(5, "x");
  bar.Tick();
  bar.Finish();
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

}  // namespace
