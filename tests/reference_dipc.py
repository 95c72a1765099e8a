"""Independent Python references for the control math, written from the paper and its ERRATA.

Nothing here is translated from our Rust code: the plant is Eq. (9) of the paper with the C matrix
corrected as ERRATA 4 says, the linearization is Eq. (11), the LQR gain is Eq. (12)-(13) through
scipy's CARE solver.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg


@dataclass(frozen=True)
class Params:
    """Section 2 of the paper (L2 = 0.2 m, ERRATA 8)."""

    m0: float = 0.8
    m1: float = 0.5
    m2: float = 0.3
    L1: float = 0.3
    L2: float = 0.2
    J1: float = 0.015
    J2: float = 0.009
    g: float = 9.8

    def b(self):
        l1, l2 = self.L1 / 2, self.L2 / 2
        m0, m1, m2, L1, J1, J2 = self.m0, self.m1, self.m2, self.L1, self.J1, self.J2
        return (
            m0 + m1 + m2,
            m1 * l1 + m2 * L1,
            m2 * l2,
            m1 * l1**2 + J1 + m2 * L1**2,
            m2 * L1 * l2,
            m2 * l2**2 + J2,
        )


def matrices(p: Params, q: np.ndarray, qd: np.ndarray):
    """D(q), C(q, q̇) (corrected signs), G(q), H of Eq. (9)."""
    b1, b2, b3, b4, b5, b6 = p.b()
    _, t1, t2 = q
    _, w1, w2 = qd
    D = np.array([
        [b1, b2 * np.cos(t1), b3 * np.cos(t2)],
        [b2 * np.cos(t1), b4, b5 * np.cos(t1 - t2)],
        [b3 * np.cos(t2), b5 * np.cos(t1 - t2), b6],
    ])
    C = np.array([
        [0.0, -b2 * np.sin(t1) * w1, -b3 * np.sin(t2) * w2],
        [0.0, 0.0, +b5 * np.sin(t1 - t2) * w2],
        [0.0, -b5 * np.sin(t1 - t2) * w1, 0.0],
    ])
    G = np.array([0.0, -b2 * p.g * np.sin(t1), -b3 * p.g * np.sin(t2)])
    H = np.array([1.0, 0.0, 0.0])
    return D, C, G, H


def f(p: Params, x: np.ndarray, force: float) -> np.ndarray:
    """ẋ of the nonlinear plant, x = [θ0 θ1 θ2 θ̇0 θ̇1 θ̇2]."""
    q, qd = x[:3], x[3:]
    D, C, G, H = matrices(p, q, qd)
    qdd = np.linalg.solve(D, H * force - C @ qd - G)
    return np.concatenate([qd, qdd])


def energy(p: Params, x: np.ndarray) -> float:
    D, _, _, _ = matrices(p, x[:3], x[3:])
    _, b2, b3, _, _, _ = p.b()
    return 0.5 * x[3:] @ D @ x[3:] + p.g * (b2 * np.cos(x[1]) + b3 * np.cos(x[2]))


def linearize(p: Params):
    """A, B of Eq. (11): A = [[0, I], [-D(0)^-1 dG/dq, 0]], B = [0; D(0)^-1 H]."""
    b1, b2, b3, b4, b5, b6 = p.b()
    D0 = np.array([[b1, b2, b3], [b2, b4, b5], [b3, b5, b6]])
    dG = np.diag([0.0, -b2 * p.g, -b3 * p.g])
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = -np.linalg.solve(D0, dG)
    B = np.zeros((6, 1))
    B[3:, 0] = np.linalg.solve(D0, np.array([1.0, 0.0, 0.0]))
    return A, B


def numerical_jacobian(p: Params, h: float = 1e-6):
    """Central differences of `f` at the upright equilibrium (cross-checks `linearize`)."""
    A = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        A[:, j] = (f(p, e, 0.0) - f(p, -e, 0.0)) / (2 * h)
    B = ((f(p, np.zeros(6), h) - f(p, np.zeros(6), -h)) / (2 * h)).reshape(6, 1)
    return A, B


def lqr(A, B, Q, R):
    """K = R^-1 B^T P with P the stabilizing CARE solution (Eq. 12-13)."""
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P)
