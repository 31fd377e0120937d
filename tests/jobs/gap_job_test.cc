// The gap study on a small grid (the full study is `epinet gap`): the open-loop
// divergence values of docs/method.md §6 and the basins' basic shape.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "epinet/jobs/gap_job.h"
#include "support/mujoco_fixture.h"

namespace epinet {
namespace {

// The training ranges are the study's, whatever the strategy: with recovery on, the MuJoCo
// cart-pole's small-signal default (0.01°) must not replace them.
TEST(MujocoGap, TrainingRangesAreHonouredWithRecovery) {
  Config s;
  s.Set("plant", "cartpole");
  s.Set("backend", ToString(BackendKind::kMujoco));
  s.Set("recover", true);
  GapSettings g;
  g.theta0_max_deg = 10.0;
  g.theta0_step_deg = 10.0;
  g.train_theta0_max_deg = {2.0};
  g.trajectory_theta0_deg = {};
  const GapResult r = RunGapStudy(s, g);
  const auto& t = r.summary["training"];
  EXPECT_EQ(t["learned_mujoco_2deg"]["trained_theta0_max"], 2.0);
  EXPECT_EQ(t["learned_linear"]["trained_theta0_max"], 10.0);
  EXPECT_EQ(t["learned_linear"]["trained_sigma2"], 0.01);
}

TEST(MujocoGap, OpenLoopTableAndBasinsOnASmallGrid) {
  Config s;
  s.Set("plant", "cartpole");
  s.Set("backend", ToString(BackendKind::kMujoco));
  GapSettings g;
  g.theta0_max_deg = 20.0;
  g.theta0_step_deg = 10.0;
  g.train_theta0_max_deg = {2.0};
  g.trajectory_theta0_deg = {10.0};
  const GapResult r = RunGapStudy(s, g);
  ASSERT_EQ(r.openloop.size(), 4u);
  // docs/method.md §6: θ error of the exact linearisation after 0.5 s at zero force:
  // 5° → 1.6°, 10° → 9.5°, 20° → 40°, 30° → 84°; from 5° the paper's Euler model predicts ~23°
  // where MuJoCo reaches ~39°.
  const double spec[4] = {1.6, 9.5, 40.0, 84.0};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.openloop[i].linearised_error_deg(), spec[i], 0.05 * spec[i] + 0.25) << i;
  EXPECT_NEAR(r.openloop[0].mujoco_deg, 39.0, 1.0);
  EXPECT_NEAR(r.openloop[0].euler_deg, 23.0, 1.0);
  // The linear model balances every start; MuJoCo loses the pole from 20°.
  const auto& b = r.summary["basins"];
  for (const char* c : {"W_star_paper", "W_star_mujoco", "learned_linear", "learned_mujoco_2deg"}) {
    ASSERT_TRUE(b.contains(c)) << c;
    EXPECT_EQ(b[c]["linear"]["max_balanced_theta0_deg"], 20.0) << c;
    EXPECT_EQ(b[c]["mujoco"]["max_balanced_theta0_deg"], 10.0) << c;
  }
  EXPECT_EQ(r.rows.size(), 4u * 2u * 3u);
  const std::string dir = (std::filesystem::temp_directory_path() / ("epinet_gap_" + std::to_string(::getpid()))).string();
  WriteGapOutputs(dir, r);
  std::ifstream csv(dir + "/gap.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "theta0_deg,controller,plant,success,max_abs_theta_deg,cost");
  for (const char* f : {"gap.json", "gap_trajectories.csv", "openloop.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace epinet
