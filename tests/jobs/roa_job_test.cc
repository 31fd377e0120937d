// The region-of-attraction study (`epinet roa`, docs/roa.md) on small grids: its θ̇0 = 0 row
// against the gap study's basin, the certificates against the map, independence of the thread
// count, the slice's axes and its bad inputs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "epinet/core/error.h"
#include "epinet/jobs/gap_job.h"
#include "epinet/jobs/roa_job.h"
#include "epinet/known_model/lqr.h"
#include "epinet/plants/resolve.h"
#include "support/mujoco_fixture.h"
#include "support/temp_dir.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

Config CartPole() {
  Config c;
  c.Set("plant", "cartpole");
  c.Set("backend", ToString(BackendKind::kMujoco));
  return c;
}

RoaSettings Small(int points = 13, int samples = 200) {
  RoaSettings g;
  g.points = points;
  g.samples = samples;
  g.jobs = 2;
  return g;
}

using test::Slurp;

const RoaController& Find(const RoaResult& r, const std::string& name) {
  for (const RoaController& c : r.controllers)
    if (c.name == name) return c;
  throw std::runtime_error("no controller " + name);
}

// The cart-pole's default slice: θ × θ̇, θ over ±60° with 0 on the grid.
TEST(Roa, CartPoleSliceIsThetaByThetaDot) {
  const auto [x, y] = ResolveRoaAxes(CartPole(), Small());
  EXPECT_EQ(x.name, "qpos:hinge");
  EXPECT_EQ(y.name, "qvel:hinge");
  EXPECT_EQ(x.index, 1);
  EXPECT_EQ(y.index, 3);
  EXPECT_EQ(x.unit, "deg");
  EXPECT_EQ(y.unit, "deg/s");
  EXPECT_EQ(x.lo, -60.0);
  EXPECT_EQ(x.hi, 60.0);
  EXPECT_GT(y.hi, 60.0);  // ±60° times the unstable mode's rate (> 1/s)
  EXPECT_EQ(y.lo, -y.hi);
}

// A generic model: the joint whose position dominates the least stable open-loop mode. On the
// tilted double pole that is the upper hinge, not the cart's slide or the lower hinge.
TEST(Roa, GenericSliceFollowsTheLeastStableMode) {
  Config c;
  c.Set("plant", "mjcf");
  c.Set("backend", ToString(BackendKind::kMujoco));
  c.Set("model", mjtest::TestDataPath("mjcf/tilted_double_pole.xml"));
  const auto [x, y] = ResolveRoaAxes(c, Small());
  EXPECT_EQ(x.name, "qpos:hinge2");  // the upper pole leads the unstable mode
  EXPECT_EQ(y.name, "qvel:hinge2");
  // The held arm: its least stable mode is the shoulder's, its most stable the elbow's.
  c.Set("model", mjtest::TestDataPath("mjcf/held_arm.xml"));
  EXPECT_EQ(ResolveRoaAxes(c, Small()).first.name, "qpos:shoulder");
}

// The θ̇0 = 0 row of the MuJoCo map gives W*_mujoco's basin of `epinet gap` to one grid step.
TEST(Roa, ZeroVelocityRowAgreesWithTheGapBasin) {
  GapSettings gs;
  gs.theta0_max_deg = 24.0;
  gs.theta0_step_deg = 1.0;
  gs.train_theta0_max_deg = {};
  gs.trajectory_theta0_deg = {};
  const GapResult gap = RunGapStudy(CartPole(), gs);
  const double gap_basin = gap.summary["basins"]["W_star_mujoco"]["mujoco"]["max_balanced_theta0_deg"].get<double>();
  RoaSettings g = Small(21, 0);
  const RoaResult r = RunRoa(CartPole(), g);
  const double step = (r.x.hi - r.x.lo) / (r.points - 1);
  const double roa_basin =
      r.summary["controllers"]["W_star_mujoco"]["plants"]["mujoco"]["basin_along_x_at_y0"].get<double>();
  EXPECT_GT(gap_basin, 5.0);
  EXPECT_LE(roa_basin, gap_basin + 1e-9);  // the coarser grid can only stop sooner
  EXPECT_GT(roa_basin, gap_basin - step - 1e-9);
}

// A grid start inside a certified set returns; each available certificate says so, and the
// known model's Lyapunov matrix decreases on the linearisation it was solved on.
TEST(Roa, EveryCertifiedStartReturns) {
  const RoaResult r = RunRoa(CartPole(), Small());
  ASSERT_EQ(r.certificates.size(), 2u);  // lyapunov for W*_mujoco and W*_paper
  for (const RoaCertificate& c : r.certificates) {
    ASSERT_TRUE(c.available) << c.controller << " " << c.why_not;
    EXPECT_EQ(c.source, "lyapunov");
    EXPECT_TRUE(c.decreases_on_linearisation);
    EXPECT_GT(c.inside, 0) << c.controller;
    EXPECT_EQ(c.inside_not_returned, 0) << c.controller;
    EXPECT_GT(c.level, 0);
    EXPECT_LT(c.slice_fraction, 1.0);  // the slice reaches starts that fall: some sample violates
  }
}

// On the cart's slice (x, ẋ) one step from each grid start misses where V rises: the pole tips
// as the cart moves, off the slice. Every transition of the grid's MuJoCo episodes is a sample of
// the map too, and with them no certified start fails to return (with the starts' own steps
// alone, 4 of the 25 did).
TEST(Roa, EpisodeTransitionsAreSamplesOfTheMap) {
  RoaSettings g = Small(5, 0);
  g.axes = {"qpos:slider", "qvel:slider"};
  g.x_range = std::make_pair(-2.0, 2.0);
  g.y_range = std::make_pair(-4.0, 4.0);
  const RoaResult r = RunRoa(CartPole(), g);
  ASSERT_EQ(r.certificates.size(), 2u);
  for (const RoaCertificate& c : r.certificates) {
    SCOPED_TRACE(c.controller);
    EXPECT_EQ(c.inside_not_returned, 0);
    EXPECT_GT(c.inside, 0);
    EXPECT_GT(c.samples_trajectory, 25 * 10);
    EXPECT_EQ(c.samples_full, 0);
  }
}

// On the (x, θ) slice the full-state samples find violations the grid's episodes do not reach,
// and lower the level.
TEST(Roa, FullStateSamplesLowerTheLevelOffTheSlice) {
  RoaSettings g = Small(5, 0);
  g.axes = {"qpos:slider", "qpos:hinge"};
  const RoaResult without = RunRoa(CartPole(), g);
  g.samples = 400;
  const RoaResult with = RunRoa(CartPole(), g);
  for (size_t i = 0; i < 2; ++i) {
    SCOPED_TRACE(with.certificates[i].controller);
    EXPECT_LT(with.certificates[i].level, without.certificates[i].level);
    EXPECT_EQ(with.certificates[i].inside_not_returned, 0);
  }
}

// Without feedback the point mass stays where it starts: a start off the target neither returns
// nor falls ("stayed"), the target itself has returned at once, and with no stable closed loop
// the known model has no Lyapunov matrix to certify with.
TEST(Roa, UncontrolledPointMassStays) {
  Config c;
  c.Set("plant", "pointmass");
  c.Set("backend", ToString(BackendKind::kMujoco));
  RoaSettings g = Small(3, 0);
  g.stars = false;
  const int n = Resolve(c).n, dim = Resolve(c).state_dim();
  g.given.push_back({"zero", Eigen::MatrixXd::Zero(n, dim), std::nullopt});
  const RoaResult r = RunRoa(c, g);
  const RoaController& zero = Find(r, "zero");
  for (const RoaPoint& p : zero.mujoco) {
    SCOPED_TRACE(std::to_string(p.x) + ", " + std::to_string(p.y));
    EXPECT_EQ(p.outcome, p.x == 0 && p.y == 0 ? "returned" : "stayed");
  }
  ASSERT_EQ(r.certificates.size(), 1u);
  EXPECT_FALSE(r.certificates[0].available);
  EXPECT_NE(r.certificates[0].why_not.find("unstable"), std::string::npos);
}

// A grid start already past the fall angle violates: the level stays below its V (V of a slice
// start is d'P_slice d in the axes' units).
TEST(Roa, StartsPastTheFallAngleBoundTheLevel) {
  RoaSettings g = Small(5, 0);
  g.x_range = std::make_pair(-100.0, 100.0);  // ±100° > fall_angle 90°
  g.y_range = std::make_pair(-10.0, 10.0);
  const RoaResult r = RunRoa(CartPole(), g);
  int fallen = 0;
  for (const RoaCertificate& c : r.certificates) {
    ASSERT_TRUE(c.available);
    for (const RoaPoint& p : Find(r, c.controller).mujoco) {
      if (std::abs(p.x) <= 90.0) continue;
      ++fallen;
      const Eigen::Vector2d d(p.x, p.y);
      EXPECT_LE(c.level, d.dot(c.P_slice * d) * (1 + 1e-12)) << c.controller << " at " << p.x << ", " << p.y;
    }
  }
  EXPECT_EQ(fallen, 2 * 2 * 5);  // two certificates × two columns × five rows
}

// The slice's origin returns at once, starts near ±60° fall on MuJoCo, and the linear theory
// predicts a larger basin than MuJoCo shows.
TEST(Roa, MapShowsTheGap) {
  const RoaResult r = RunRoa(CartPole(), Small());
  const RoaController& c = Find(r, "W_star_mujoco");
  const int N = r.points, centre = (N / 2) * N + N / 2;
  EXPECT_EQ(c.mujoco[centre].outcome, "returned");
  EXPECT_EQ(c.mujoco[centre].time_to_return, 0.0);
  EXPECT_EQ(c.mujoco[(N / 2) * N + 0].outcome, "fell");  // θ0 = −60°, θ̇0 = 0
  auto returned = [](const std::vector<RoaPoint>& pts) {
    long k = 0;
    for (const RoaPoint& p : pts) k += p.outcome == "returned";
    return k;
  };
  EXPECT_GT(returned(c.linearised), returned(c.mujoco));
}

// The same bytes whatever the thread count.
TEST(Roa, OutputsDoNotDependOnTheThreadCount) {
  const fs::path d = fs::temp_directory_path() / ("epinet_roa_" + std::to_string(::getpid()));
  RoaSettings one = Small(9, 100), three = Small(9, 100);
  one.jobs = 1;
  three.jobs = 3;
  WriteRoaOutputs((d / "one").string(), RunRoa(CartPole(), one));
  WriteRoaOutputs((d / "three").string(), RunRoa(CartPole(), three));
  for (const char* f : {"roa.csv", "roa_summary.csv", "certificates.csv", "roa.json"})
    EXPECT_EQ(Slurp(d / "one" / f), Slurp(d / "three" / f)) << f;
  fs::remove_all(d);
}

// A given policy with the known model's exact Q-function: its learned-H certificate is the
// Lyapunov function of the discounted value, and with H = H_W, [I; W]' H [I; W] = P_W.
TEST(Roa, ValueFromQFunctionIsTheKnownValue) {
  Eigen::MatrixXd A(2, 2), B(2, 1), Q = Eigen::MatrixXd::Identity(2, 2), R = Eigen::MatrixXd::Identity(1, 1);
  A << 1.0, 0.1, 0.2, 0.9;
  B << 0.0, 0.1;
  const double gamma = 0.95;
  const DareResult d = DiscountedDare(A, B, Q, R, gamma);
  const Eigen::MatrixXd H = QFunction(A, B, Q, R, d.P, gamma);
  EXPECT_LT((ValueFromQFunction(H, d.W) - d.P).norm(), 1e-9 * d.P.norm());
  EXPECT_THROW(ValueFromQFunction(H, Eigen::MatrixXd::Zero(1, 3)), std::invalid_argument);
}

// A policy given in memory runs on the study's problem; without H only the known model certifies.
TEST(Roa, GivenPolicyRunsOnTheStudysProblem) {
  RoaSettings g = Small(9, 100);
  g.stars = false;
  const RoaResult base = RunRoa(CartPole(), Small(9, 0));
  const RoaController& star = Find(base, "W_star_mujoco");
  g.given.push_back({"mine", star.W, std::nullopt});
  const RoaResult r = RunRoa(CartPole(), g);
  ASSERT_EQ(r.controllers.size(), 1u);
  EXPECT_EQ(r.controllers[0].name, "mine");
  ASSERT_EQ(r.certificates.size(), 1u);  // no H: the known model's alone
  EXPECT_EQ(r.certificates[0].source, "lyapunov");
  // The same W gives the same map as W*_mujoco.
  for (size_t i = 0; i < star.mujoco.size(); ++i) EXPECT_EQ(r.controllers[0].mujoco[i].outcome, star.mujoco[i].outcome);
}

struct BadRoa {
  const char* name;
  std::function<void(RoaSettings&)> edit;
  const char* message;
};

class RoaBadInput : public ::testing::TestWithParam<BadRoa> {};

TEST_P(RoaBadInput, IsAConfigErrorNamingTheProblem) {
  RoaSettings g = Small();
  GetParam().edit(g);
  try {
    ResolveRoaAxes(CartPole(), g);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(GetParam().message), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Roa, RoaBadInput,
    ::testing::Values(BadRoa{"UnknownKind", [](RoaSettings& g) { g.axes = {"qacc:hinge", "qvel:hinge"}; }, "qpos:JOINT"},
                      BadRoa{"UnmappedJoint", [](RoaSettings& g) { g.axes = {"qpos:nope", "qvel:hinge"}; },
                             "not a mapped joint"},
                      BadRoa{"SameAxisTwice", [](RoaSettings& g) { g.axes = {"qpos:hinge", "qpos:#1"}; }, "twice"},
                      BadRoa{"OneAxis", [](RoaSettings& g) { g.axes = {"qpos:hinge"}; }, "two axes"},
                      BadRoa{"TooFewPoints", [](RoaSettings& g) { g.points = 2; }, "--points"},
                      BadRoa{"TooManySamples", [](RoaSettings& g) { g.samples = 2000000; }, "--samples"},
                      BadRoa{"EmptyRange", [](RoaSettings& g) { g.x_range = std::make_pair(5.0, 5.0); }, "--x-range"},
                      BadRoa{"NanRange", [](RoaSettings& g) { g.y_range = std::make_pair(NAN, 1.0); }, "--y-range"}),
    [](const ::testing::TestParamInfo<BadRoa>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace epinet
