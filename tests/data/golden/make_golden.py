#!/usr/bin/env python3
"""Golden cost matrices and optimal feedback W* for the two presets (seed 1, n = 10), computed
independently of epinet's C++ from the paper's equations (§III-A, §III-B; docs/method.md §3, §4)
with SciPy's DARE solver.

The only input taken from epinet is the readout b, which is a draw from the run's seed: it is read
from the `problem.json` that `epinet learn --backend linear --seed 1` writes and stored here too,
so the test also pins the seed's draw.

Usage: make_golden.py POINTMASS_PROBLEM_JSON CARTPOLE_PROBLEM_JSON   (writes *.csv beside itself)
"""
import json
import os
import sys

import numpy as np
from scipy.linalg import solve_discrete_are

DT, GAMMA = 0.1, 0.99


def point_mass_plant():
    lam = 0.25
    Ad = np.eye(4)
    Ad[0:2, 2:4] = DT * np.eye(2)
    Ad[2:4, 2:4] = (1 - DT * lam) * np.eye(2)
    Bd = np.zeros((4, 2))
    Bd[2:4, :] = DT * np.eye(2)
    return Ad, Bd


def cart_pole_plant():
    mp, l, I, M, bf, g = 0.2, 0.3, 0.006, 0.5, 0.1, 9.8
    den = I * (M + mp) + M * mp * l * l
    J = I + mp * l * l
    Ac = np.zeros((4, 4))
    Ac[0, 2] = Ac[1, 3] = 1.0
    Ac[2, 1] = mp * mp * g * l * l / den
    Ac[2, 2] = -J * bf / den
    Ac[3, 1] = mp * g * l * (M + mp) / den
    Ac[3, 2] = -mp * l * bf / den
    Bc = np.array([[0.0], [0.0], [J / den], [mp * l / den]])
    return np.eye(4) + DT * Ac, DT * Bc


def augment(Ad, Bd, b):
    s, n = Ad.shape[0], b.shape[1]
    A = np.zeros((s + n, s + n))
    A[:s, :s] = Ad
    A[:s, s:] = Bd @ b
    A[s:, s:] = np.eye(n)
    B = np.zeros((s + n, n))
    B[s:, :] = DT * np.eye(n)
    return A, B


def costs(plant, n):
    Q = np.zeros((4 + n, 4 + n))
    if plant == "pointmass":
        Q[0, 0] = Q[1, 1] = 10.0  # Q1 = 10 I on Ψ, 0 on ν
    else:
        Q[:4, :4] = np.diag([1.0, 10.0, 1.0, 10.0])  # ρ_p, ρ_θ, ρ_v, ρ_ω
    Q[4:, 4:] = 2.0 * np.eye(n)  # S = 2 I on x
    return Q, 2.0 * np.eye(n)    # R = 2 I


def optimum(A, B, Q, R):
    sg = np.sqrt(GAMMA)
    P = solve_discrete_are(sg * A, sg * B, Q, R)
    return -np.linalg.solve(R + GAMMA * B.T @ P @ B, GAMMA * B.T @ P @ A)


def write(name, M):
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), name)
    np.savetxt(path, np.atleast_2d(M), delimiter=",", fmt="%.17g")


def main():
    for plant, path in zip(("pointmass", "cartpole"), sys.argv[1:3]):
        b = np.array(json.load(open(path))["b"])
        Ad, Bd = point_mass_plant() if plant == "pointmass" else cart_pole_plant()
        A, B = augment(Ad, Bd, b)
        Q, R = costs(plant, b.shape[1])
        W = optimum(A, B, Q, R)
        write(f"{plant}_seed1_b.csv", b)
        write(f"{plant}_seed1_Q.csv", Q)
        write(f"{plant}_seed1_R.csv", R)
        write(f"{plant}_seed1_Wstar.csv", W)
        print(plant, "rho(A+BW*) =", max(abs(np.linalg.eigvals(A + B @ W))))


if __name__ == "__main__":
    main()
