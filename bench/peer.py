#!/usr/bin/python3
"""NumPy peer of one epinet policy iteration (point mass, docs/method.md §2–3).

Same problem as bench_learner's BM_PolicyIteration: an episode of T steps under W = W*/2 with
exploration, the quadratic Bellman features, numpy.linalg.lstsq (LAPACK gelsd), the greedy
update. Prints one JSON line per n: seconds per iteration and H_eval_err against the known H_W.
"""
import json
import sys
import time

import numpy as np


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


def one_iteration(A, B, Q, R, W, gamma, sigma2, T, rng):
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
    theta = np.linalg.lstsq(Phi, c, rcond=None)[0]
    H = np.zeros((N, N))
    H[iu] = theta
    H = H + H.T - np.diag(np.diag(H))
    W_next = -np.linalg.solve(H[ns:, ns:], H[ns:, :ns])
    return H, W_next


def main():
    sizes = [int(a) for a in sys.argv[1:]] or [10, 20]
    rng = np.random.default_rng(1)
    for n in sizes:
        A, B, Q, R = point_mass(n, rng)
        gamma, sigma2 = 0.99, 0.01
        N = 4 + 2 * n
        p = N * (N + 1) // 2
        T = 500 if n == 10 else 2 * p
        W = 0.5 * dare(A, B, Q, R, gamma)
        HW = q_function(A, B, Q, R, W, gamma)
        reps = 5 if n <= 10 else 2
        times, err = [], 0.0
        for _ in range(reps):
            t0 = time.perf_counter()
            H, _ = one_iteration(A, B, Q, R, W, gamma, sigma2, T, rng)
            times.append(time.perf_counter() - t0)
            err = np.linalg.norm(H - HW) / np.linalg.norm(HW)
        print(json.dumps({"n": n, "T": T, "p": p, "seconds": min(times), "H_eval_err": err}), flush=True)


if __name__ == "__main__":
    main()
