// Linear models of the paper's plants and of the augmented plant+network system
// (Mallik & Ching, §II and Appendix; docs/method.md §1, §3, §4).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "epinet/core/cost.h"

namespace epinet {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Continuous-time plant  d/dt [Ψ; ν] = Ac [Ψ; ν] + Bc F,  F ∈ R^a the actuator input.
struct ContinuousPlant {
  MatrixXd Ac;  // 2m × 2m
  MatrixXd Bc;  // 2m × a
  int m() const { return static_cast<int>(Ac.rows()) / 2; }
  int a() const { return static_cast<int>(Bc.cols()); }
};

// Discrete plant  [Ψ; ν]_{t+1} = Ad [Ψ; ν]_t + Bd F_t.
struct DiscretePlant {
  MatrixXd Ad;  // 2m × 2m
  MatrixXd Bd;  // 2m × a
};

// Point mass, paper §III-A: Ψ̇ = ν, ν̇ = −λ_v ν + F / mass (mass 1 in the paper).
struct PointMassParams {
  double lambda_v = 0.25;
  double mass = 1.0;
};

// Cart-pole, paper §III-B (θ from upright), linearised about the upright equilibrium.
struct CartPoleParams {
  double mp = 0.2;     // pole mass
  double l = 0.3;      // pivot to pole centre of mass
  double I = 0.006;    // pole inertia about its centre of mass
  double M = 0.5;      // cart mass
  double bf = 0.1;     // cart friction
  double g = 9.8;
};

// The nominal (deliberately wrong) cart-pole used to design the stabilising W0
// (docs/method.md §4): M +40 %, mp −40 %, l +30 %, I +50 %, b_f −50 %.
CartPoleParams NominalCartPole(const CartPoleParams& truth);

ContinuousPlant PointMassContinuous(const PointMassParams& p);
// v̇ = (−(I+mp l²) b_f v + mp² g l² θ + (I+mp l²) F)/den,
// ω̇ = (−mp l b_f v + mp g l (M+mp) θ + mp l F)/den,  den = I(M+mp) + M mp l².
ContinuousPlant CartPoleContinuous(const CartPoleParams& p);

// Forward Euler with step dt: Ad = I + dt Ac, Bd = dt Bc (the paper's discretisation).
DiscretePlant DiscretizeEuler(const ContinuousPlant& c, double dt);
// Exact zero-order hold: expm(dt [[Ac, Bc], [0, 0]]) = [[Ad, Bd], [0, I]].
DiscretePlant DiscretizeZoh(const ContinuousPlant& c, double dt);

// The augmented system of §II, Ω = [Ψ; ν; x] ∈ R^{n'}, n' = 2m + n, u ∈ R^n:
//   A = [[Ad, Bd b], [0, I_n]],  B = [0; dt I_n],  with b ∈ R^{a×n} the readout.
// Units listed in `lesion` have their columns of b zeroed (paper §III-C).
struct AugmentedSystem {
  MatrixXd A;  // n' × n'
  MatrixXd B;  // n' × n
  int m = 0;   // plant position dimension
  int n = 0;   // network size
  int state_dim() const { return static_cast<int>(A.rows()); }
};
// @throws std::invalid_argument if the shapes disagree, dt ≤ 0 or a lesion index is out of range.
AugmentedSystem Augment(const DiscretePlant& plant, const MatrixXd& b, double dt,
                        const std::vector<int>& lesion = {});

// b with the listed columns zeroed.
MatrixXd LesionReadout(const MatrixXd& b, const std::vector<int>& lesion);

// The paper's cost weights, Q = blkdiag(Qpsi, Qnu, S) and R (docs/method.md §3, §4).
CostWeights PointMassCost(int n, double q_psi = 10.0, double s = 2.0, double r = 2.0);
CostWeights CartPoleCost(int n, double rho_p = 1.0, double rho_theta = 10.0, double rho_v = 1.0,
                         double rho_omega = 10.0, double s = 2.0, double r = 2.0);

}  // namespace epinet
