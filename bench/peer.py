#!/usr/bin/python3
"""NumPy / SciPy peers of one epinet policy iteration (point mass, docs/method.md §2–3).

Same problem as bench_learner's BM_PolicyIteration: an episode of T steps under W = W*/2 with
exploration, the quadratic Bellman features, a least-squares solve, the greedy update. Methods:

  numpy_lstsq   the whole iteration with numpy.linalg.lstsq (LAPACK gelsd, SVD based);
  qr_multiply   the solve alone: column equilibration A = Φ D⁻¹, scipy.linalg.qr_multiply
                (dgeqrf + dormqr: Qᵀy without forming Q), solve_triangular, θ = D⁻¹x — the
                algorithm of epinet's `qr` solver on LAPACK;
  gelsy         the solve alone: scipy.linalg.lstsq(lapack_driver='gelsy').

Prints a JSON line with the BLAS in use and the DGEMM rate of numpy.matmul at 2000 × 2000, then
one JSON line per (n, method): minimum seconds over the repetitions and H_eval_err against the
known H_W.   Usage: peer.py [--methods a,b] [--reps k] n...
"""
import argparse
import ctypes
import json
import os
import time

import numpy as np
import scipy
import scipy.linalg as sla


def point_mass(n, rng):
    dt, lam = 0.1, 0.25
    b = rng.uniform(0.0, 1.0, size=(2, n))
    ns = 4 + n
    A = np.zeros((ns, ns))
    A[:4, :4] = np.block([[np.eye(2), dt * np.eye(2)], [np.zeros((2, 2)), (1 - dt * lam) * np.eye(2)]])
    A[2:4, 4:] = dt * b
    A[4:, 4:] = np.eye(n)
    B = np.zeros((ns, n))
    B[4:, :] = dt * np.eye(n)
    Q = np.zeros((ns, ns))
    Q[:2, :2] = 10 * np.eye(2)
    Q[4:, 4:] = 2 * np.eye(n)
    R = 2 * np.eye(n)
    return A, B, Q, R


def stein(M, C, gamma, iters=60):
    """P = C + gamma M' P M by doubling (M stable after the discount)."""
    P, Mk, g = C.copy(), np.sqrt(gamma) * M, 1.0
    for _ in range(iters):
        P = P + Mk.T @ P @ Mk
        Mk = Mk @ Mk
        if np.abs(Mk).max() < 1e-18:
            break
    return P


def dare(A, B, Q, R, gamma, iters=500):
    """Discounted DARE by Hewer iterations from a stabilising start (oracle only)."""
    n = B.shape[1]
    W = np.zeros((n, A.shape[0]))
    for _ in range(iters):
        P = stein(A + B @ W, Q + W.T @ R @ W, gamma)
        Wn = -np.linalg.solve(R + gamma * B.T @ P @ B, gamma * B.T @ P @ A)
        if np.linalg.norm(Wn - W) <= 1e-14 * np.linalg.norm(Wn):
            return Wn
        W = Wn
    return W


def q_function(A, B, Q, R, W, gamma):
    P = stein(A + B @ W, Q + W.T @ R @ W, gamma)
    return np.block([[Q + gamma * A.T @ P @ A, gamma * A.T @ P @ B],
                     [gamma * B.T @ P @ A, R + gamma * B.T @ P @ B]])


def features(Z, iu, scale):
    """Rows phi(z): upper triangle of z z', off-diagonal doubled."""
    return Z[:, iu[0]] * Z[:, iu[1]] * scale


def episode(A, B, Q, R, W, gamma, sigma2, T, rng):
    """The Bellman regression (Φ, c) of one episode under W with exploration."""
    ns, n = B.shape
    N = ns + n
    iu = np.triu_indices(N)
    scale = np.where(iu[0] == iu[1], 1.0, 2.0)
    Om = np.zeros(ns)
    Om[0] = -1.0
    Z = np.empty((T, N))
    Zn = np.empty((T, N))
    c = np.empty(T)
    for t in range(T):
        u = W @ Om + np.sqrt(sigma2) * rng.standard_normal(n)
        c[t] = Om @ Q @ Om + u @ R @ u
        nxt = A @ Om + B @ u
        Z[t, :ns], Z[t, ns:] = Om, u
        Zn[t, :ns], Zn[t, ns:] = nxt, W @ nxt
        Om = nxt
    Phi = features(Z, iu, scale) - gamma * features(Zn, iu, scale)
    return Phi, c


def unpack(theta, N):
    iu = np.triu_indices(N)
    H = np.zeros((N, N))
    H[iu] = theta
    return H + H.T - np.diag(np.diag(H))


def greedy(H, ns):
    return -np.linalg.solve(H[ns:, ns:], H[ns:, :ns])


def solve_numpy(Phi, c):
    return np.linalg.lstsq(Phi, c, rcond=None)[0]


def solve_qr_multiply(A, c):
    """A is a Fortran-ordered copy of Φ and is overwritten."""
    scale = np.linalg.norm(A, axis=0)
    scale[~(scale > 0) | ~np.isfinite(scale)] = 1.0
    A /= scale
    qtc, R = sla.qr_multiply(A, c, mode="right", overwrite_a=True)
    x = sla.solve_triangular(R, qtc, lower=False, check_finite=False)
    return x / scale


def solve_gelsy(A, c):
    return sla.lstsq(A, c, lapack_driver="gelsy", overwrite_a=True, check_finite=False)[0]


def blas_info():
    try:
        lib = ctypes.CDLL("libopenblas.so.0")
        lib.openblas_get_corename.restype = ctypes.c_char_p
        return "OpenBLAS %s core, %d threads" % (lib.openblas_get_corename().decode(), lib.openblas_get_num_threads())
    except (OSError, AttributeError):
        return "not OpenBLAS"


def dgemm_rate(m=2000, reps=5):
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((m, m)), rng.standard_normal((m, m))
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t0)
    return 2.0 * m ** 3 / best / 1e9


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sizes", nargs="*", type=int, default=[10, 20])
    ap.add_argument("--methods", default="numpy_lstsq,qr_multiply,gelsy")
    ap.add_argument("--reps", type=int, default=0, help="repetitions (default: 5 for p < 1000, else 2)")
    ap.add_argument("--max-numpy-n", type=int, default=20, help="numpy_lstsq only up to this n")
    args = ap.parse_args()
    methods = args.methods.split(",")
    print(json.dumps({"peer": "numpy %s, scipy %s" % (np.__version__, scipy.__version__), "blas": blas_info(),
                      "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE", "(unset)"),
                      "dgemm_gflops": dgemm_rate()}), flush=True)
    rng = np.random.default_rng(1)
    for n in args.sizes:
        A, B, Q, R = point_mass(n, rng)
        gamma, sigma2 = 0.99, 0.01
        ns, N = 4 + n, 4 + 2 * n
        p = N * (N + 1) // 2
        T = 500 if n == 10 else 2 * p
        W = 0.5 * dare(A, B, Q, R, gamma)
        HW = q_function(A, B, Q, R, W, gamma)
        reps = args.reps or (5 if p < 1000 else 2)
        err = lambda theta: float(np.linalg.norm(unpack(theta, N) - HW) / np.linalg.norm(HW))
        if "numpy_lstsq" in methods and n <= args.max_numpy_n:
            best, e = float("inf"), 0.0
            for _ in range(reps):  # the whole iteration, as bench_learner times it
                t0 = time.perf_counter()
                Phi, c = episode(A, B, Q, R, W, gamma, sigma2, T, rng)
                theta = solve_numpy(Phi, c)
                greedy(unpack(theta, N), ns)
                best = min(best, time.perf_counter() - t0)
                e = err(theta)
            print(json.dumps({"n": n, "T": T, "p": p, "method": "numpy_lstsq", "what": "iteration",
                              "seconds": best, "H_eval_err": e}), flush=True)
        Phi, c = episode(A, B, Q, R, W, gamma, sigma2, T, rng)
        for name, fn in (("qr_multiply", solve_qr_multiply), ("gelsy", solve_gelsy)):
            if name not in methods:
                continue
            best, e = float("inf"), 0.0
            for _ in range(1 if (name == "gelsy" and p > 3000) else reps):
                Af = np.array(Phi, order="F", copy=True)  # a fresh copy, untimed (the solvers overwrite it)
                t0 = time.perf_counter()
                theta = fn(Af, c)
                best = min(best, time.perf_counter() - t0)
                e = err(theta)
            print(json.dumps({"n": n, "T": T, "p": p, "method": name, "what": "solve",
                              "seconds": best, "H_eval_err": e}), flush=True)


if __name__ == "__main__":
    main()
