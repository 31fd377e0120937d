// Parity of MuJoCo's linearisation with the paper's equations (docs/method.md §6): the
// paper side is evaluated from the physical parameters READ OUT of the loaded model, so the
// parity holds for any model of the same structure (the variant model proves it).
#include <gtest/gtest.h>

#include <cmath>

#include "epinet/plants/resolve.h"
#include "epinet/plants/registry.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
#include "epinet/known_model/lqr.h"
#include "epinet/mujoco/linearize.h"
#include "epinet/mujoco/model.h"
#include "epinet/mujoco/physics.h"
#include "support/mujoco_fixture.h"

namespace epinet {
namespace {

using mjtest::MatricesNear;
using mjtest::ModelPath;
using mjtest::MujocoTest;
using mjtest::TestDataPath;

// docs/method.md §6: continuous Jacobians by central differences match the equations to ~1e-11.
constexpr double kContinuousAtol = 1e-8;

struct Loaded {
  MjModelPtr model;
  JointMapping map;
};

Loaded Load(const std::string& path, int m, int a) {
  Loaded l;
  l.model = LoadMujocoModel(path);
  l.map = ResolveMapping(l.model.get(), {}, {}, m, a);
  return l;
}

// A copy of the model with another timestep (N substeps of dt).
MjModelPtr WithSubsteps(const mjModel* m, double dt, int N) {
  mjModel* c = mj_copyModel(nullptr, m);
  c->opt.timestep = dt / N;
  return MjModelPtr(c, [](const mjModel* p) { mj_deleteModel(const_cast<mjModel*>(p)); });
}

class MujocoParity : public MujocoTest {};

TEST_F(MujocoParity, ShippedCartPoleHasThePapersParameters) {
  const Loaded l = Load(ModelPath("cartpole.xml"), 2, 1);
  const CartPoleReadout r = ReadCartPole(l.model.get(), l.map);
  EXPECT_NEAR(r.params.M, 0.5, 1e-15);
  EXPECT_NEAR(r.params.mp, 0.2, 1e-15);
  EXPECT_NEAR(r.params.l, 0.3, 1e-15);
  EXPECT_NEAR(r.params.I, 0.006, 1e-15);
  EXPECT_NEAR(r.params.bf, 0.1, 1e-15);
  EXPECT_NEAR(r.params.g, 9.8, 1e-15);
  EXPECT_EQ(r.force_gain, 1.0);
  EXPECT_FALSE(r.unmodelled.any()) << r.unmodelled.Describe();
  EXPECT_EQ(SubstepCount(l.model.get(), 0.1), 50);
}

TEST_F(MujocoParity, ShippedPointMassHasThePapersParameters) {
  const Loaded l = Load(ModelPath("pointmass.xml"), 2, 2);
  const PointMassReadout r = ReadPointMass(l.model.get(), l.map);
  EXPECT_NEAR(r.params.mass, 1.0, 1e-15);
  EXPECT_NEAR(r.params.lambda_v, 0.25, 1e-15);
  EXPECT_EQ(r.force_gain, Eigen::Vector2d(1, 1));
  EXPECT_FALSE(r.unmodelled.any()) << r.unmodelled.Describe();
  EXPECT_EQ(l.model->opt.gravity[2], 0.0);
}

TEST_F(MujocoParity, VariantReadOutIsExact) {
  const Loaded l = Load(TestDataPath("cartpole_variant.xml"), 2, 1);
  const CartPoleReadout r = ReadCartPole(l.model.get(), l.map);
  EXPECT_NEAR(r.params.M, 0.9, 1e-14);
  EXPECT_NEAR(r.params.mp, 0.15, 1e-15);
  EXPECT_NEAR(r.params.l, 0.4, 1e-14);
  // Iyy of the full tensor, rotated back from MuJoCo's principal axes. MuJoCo's compiler
  // diagonalises fullinertia iteratively (mju_eig3): its own R diag(I) R' reproduces the tensor
  // only to ~1e-9 absolute (1.4e-7 relative), so that is the read-out's accuracy here.
  EXPECT_NEAR(r.params.I, 0.008, 5e-9);
  EXPECT_NEAR(r.params.bf, 0.3, 1e-15);
  EXPECT_NEAR(r.params.g, 9.81, 1e-15);
  EXPECT_EQ(r.force_gain, 2.0);
  EXPECT_EQ(SubstepCount(l.model.get(), 0.1), 100);
}

struct ParityCase {
  const char* file;
  const char* plant;
  int a;
};

class ContinuousParity : public MujocoTest, public ::testing::WithParamInterface<ParityCase> {};

TEST_P(ContinuousParity, JacobiansMatchThePapersEquations) {
  const ParityCase& c = GetParam();
  const std::string path = std::string(c.file).find('/') == std::string::npos ? ModelPath(c.file) : TestDataPath(c.file + 6);
  const Loaded l = Load(path, 2, c.a);
  const std::optional<PaperModelReadout> readout = FindPlant(c.plant).ReadPaperModel(l.model.get(), l.map);
  ASSERT_TRUE(readout.has_value());
  const ContinuousPlant paper = readout->continuous;
  const ContinuousPlant mj = LinearizeContinuous(l.model.get(), l.map);
  EXPECT_TRUE(MatricesNear(mj.Ac, paper.Ac, kContinuousAtol));
  EXPECT_TRUE(MatricesNear(mj.Bc, paper.Bc, kContinuousAtol));
}

INSTANTIATE_TEST_SUITE_P(Models, ContinuousParity,
                         ::testing::Values(ParityCase{"cartpole.xml", "cartpole", 1},
                                           ParityCase{"pointmass.xml", "pointmass", 2},
                                           ParityCase{"tests/cartpole_variant.xml", "cartpole", 1}),
                         [](const auto& info) {
                           return std::string(info.index == 0 ? "CartPole" : info.index == 1 ? "PointMass" : "CartPoleVariant");
                         });

// MuJoCo's (semi-implicit) Euler is first order in the substep h = dt/N: its map of one
// period is expm + κ h + O(h²). The tolerance is derived from N by Richardson extrapolation on
// the model itself: err(N) ≈ 2 ‖M_N − M_2N‖, so the map must agree with the ZOH within
// 1.1× that estimate, and N · err(N) must be constant (first order) to 2 %.
TEST_F(MujocoParity, DiscreteMapConvergesToZohAtFirstOrder) {
  for (const char* file : {"cartpole.xml", "pointmass.xml"}) {
    SCOPED_TRACE(file);
    const Loaded l = Load(ModelPath(file), 2, std::string(file) == "cartpole.xml" ? 1 : 2);
    const double dt = 0.1;
    const DiscretePlant zoh = DiscretizeZoh(LinearizeContinuous(l.model.get(), l.map), dt);
    double kappa_prev = 0.0;
    for (int N : {10, 50}) {
      const DiscretePlant mN = LinearizeDiscrete(WithSubsteps(l.model.get(), dt, N).get(), l.map, dt);
      const DiscretePlant m2N = LinearizeDiscrete(WithSubsteps(l.model.get(), dt, 2 * N).get(), l.map, dt);
      const double err = RelativeDifference(mN, zoh);
      Eigen::MatrixXd d(mN.Ad.rows(), mN.Ad.cols() + mN.Bd.cols()), z = d;
      d << mN.Ad - m2N.Ad, mN.Bd - m2N.Bd;
      z << zoh.Ad, zoh.Bd;
      const double richardson = 2.0 * d.norm() / z.norm();
      EXPECT_LE(err, 1.1 * richardson) << "N = " << N;
      EXPECT_GE(err, 0.9 * richardson) << "N = " << N;
      if (kappa_prev > 0) {
        EXPECT_NEAR(N * err, kappa_prev, 0.02 * kappa_prev) << "not first order";
      }
      kappa_prev = N * err;
      if (std::string(file) == "cartpole.xml") {
        // docs/method.md §6 golden values: 5.9e-3 at N = 10, 1.2e-3 at N = 50 (relative Frobenius
        // of [A B]).
        EXPECT_NEAR(err, N == 10 ? 5.9e-3 : 1.2e-3, N == 10 ? 0.05e-3 : 0.05e-3) << "N = " << N;
      }
    }
  }
}

TEST_F(MujocoParity, EulerVsZohGapIsReportedNotAsserted) {
  const Loaded l = Load(ModelPath("cartpole.xml"), 2, 1);
  const MujocoLinearization L = Linearize(l.model.get(), l.map, 0.1);
  // docs/method.md §4, §6: the paper's Euler map has unstable eigenvalue 1.5565, the exact sampled
  // plant 1.74457.
  EXPECT_NEAR(SpectralRadius(L.euler.Ad), 1.5565, 5e-5);
  EXPECT_NEAR(SpectralRadius(L.zoh.Ad), 1.74457, 5e-5);
  EXPECT_NEAR(SpectralRadius(L.mujoco.Ad), SpectralRadius(L.zoh.Ad), 2e-3 * SpectralRadius(L.zoh.Ad));
  const double gap = RelativeDifference(L.euler, L.zoh);
  RecordProperty("euler_vs_zoh_rel", std::to_string(gap));
  std::printf("[ report ] cart-pole Euler vs ZOH, relative Frobenius of [A B]: %.4g (MuJoCo N=50 vs ZOH: %.4g)\n", gap,
              RelativeDifference(L.mujoco, L.zoh));
  EXPECT_GT(gap, 0.01);  // the paper's discretisation really is a different map
}

TEST_F(MujocoParity, DiscreteMapOfTheLinearPointMassIsExactlyLinear) {
  // The point mass is linear, so the finite-difference map reproduces a long step exactly.
  const Loaded l = Load(ModelPath("pointmass.xml"), 2, 2);
  const DiscretePlant D = LinearizeDiscrete(l.model.get(), l.map, 0.1);
  MjDataPtr d = MakeMujocoData(l.model.get());
  d->qpos[0] = 0.7; d->qpos[1] = -0.3; d->qvel[0] = 1.5; d->qvel[1] = 0.2; d->ctrl[0] = 2.0; d->ctrl[1] = -1.0;
  Eigen::Vector4d s(0.7, -0.3, 1.5, 0.2);
  const Eigen::Vector2d F(2.0, -1.0);
  for (int k = 0; k < 50; ++k) mj_step(l.model.get(), d.get());
  const Eigen::Vector4d predicted = D.Ad * s + D.Bd * F;
  const Eigen::Vector4d actual(d->qpos[0], d->qpos[1], d->qvel[0], d->qvel[1]);
  EXPECT_TRUE(MatricesNear(actual, predicted, 1e-9));
}

// Bad input: ConfigError with MuJoCo's own message where there is one.
class MujocoInput : public ::testing::Test {};  // no fixture: these exercise MuJoCo's rejections

TEST_F(MujocoInput, MissingFile) {
  try {
    LoadMujocoModel("/nonexistent/cartpole.xml");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cartpole.xml"), std::string::npos) << e.what();
  }
}

TEST_F(MujocoInput, RejectedMjcfCarriesMujocosMessage) {
  try {
    LoadMujocoModel(TestDataPath("invalid.xml"));
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("telescope"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line";
  }
}

TEST_F(MujocoInput, TimestepMustDivideDt) {
  const MjModelPtr m = LoadMujocoModel(ModelPath("cartpole.xml"));
  EXPECT_EQ(SubstepCount(m.get(), 0.1), 50);
  EXPECT_THROW(SubstepCount(m.get(), 0.1003), ConfigError);
  EXPECT_THROW(SubstepCount(m.get(), 0.001), ConfigError);
  // A period whose quotient by the timestep lands just below a whole number in floating point
  // (0.086 / 0.002 = 42.99999999999999) is still that whole number of substeps.
  EXPECT_EQ(SubstepCount(m.get(), 0.086), 43);
  EXPECT_EQ(SubstepCount(m.get(), 0.102), 51);
}

TEST_F(MujocoInput, JointAndActuatorMapping) {
  const MjModelPtr m = LoadMujocoModel(ModelPath("cartpole.xml"));
  EXPECT_THROW(ResolveMapping(m.get(), {"slider"}, {}, 2, 1), ConfigError);          // count
  EXPECT_THROW(ResolveMapping(m.get(), {"slider", "elbow"}, {}, 2, 1), ConfigError); // unknown name
  EXPECT_THROW(ResolveMapping(m.get(), {"slider", "slider"}, {}, 2, 1), ConfigError);
  EXPECT_THROW(ResolveMapping(m.get(), {}, {}, 2, 2), ConfigError);                  // point mass needs 2 motors
  const JointMapping swapped = ResolveMapping(m.get(), {"hinge", "slider"}, {"force"}, 2, 1);
  EXPECT_EQ(swapped.joints, (std::vector<int>{1, 0}));
  EXPECT_FALSE(HasCartPoleStructure(m.get(), swapped));  // hinge first: not the paper's structure
  EXPECT_THROW(ReadCartPole(m.get(), swapped), ConfigError);
  try {
    ResolveMapping(m.get(), {"slider", "elbow"}, {}, 2, 1);
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("elbow"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("hinge"), std::string::npos) << "lists the model's joints";
  }
}

}  // namespace
}  // namespace epinet
