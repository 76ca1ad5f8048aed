"""The HHT-alpha scheme of the FE dynamics as small pure functions (the paper's Eq. 1 and
Appendix A): its constants, the weights of the effective matrix and the predictor update.

For M a + C v + K u = f with C = alpha_R M + beta_R K, a step solves
K_eff u_n+1 = f + M p + K q with K_eff = c_m M + c_k K. The state is u_n and the Newmark
predictors (ahat_n, vhat_n), from which a_n = u_n / (beta dt^2) - ahat_n and
v_n = gamma / (beta dt) u_n - vhat_n.
"""
from __future__ import annotations

import numpy as np

__all__ = ["HHT_PAPER", "effective_weights", "predictor_matrix"]

#: The paper's HHT constants (Appendix A).
HHT_PAPER = {"alpha": -0.05, "beta": 0.2756, "gamma": 0.55}


def effective_weights(dt: float, a: float, b: float, g: float, aR: float, bR: float) -> tuple[float, float]:
    """(c_m, c_k) of K_eff = c_m M + c_k K for the step dt [s], HHT constants a, b, g and
    Rayleigh damping aR [1/s], bR [s]."""
    c_m = 1 / (b * dt**2) + (1 + a) * g / (b * dt) * aR
    c_k = (1 + a) + (1 + a) * g / (b * dt) * bR
    return c_m, c_k


def predictor_matrix(dt: float, a: float, b: float, g: float, aR: float, bR: float) -> np.ndarray:
    """The (4 x 3) matrix that maps (u, ahat, vhat) of a step to the next step's ahat', vhat',
    p - (c_m / c_k) q and q / c_k. As K = (K_eff - c_m M) / c_k,

        K_eff^-1 (f + M p + K q) = K_eff^-1 (f + M (p - c_m / c_k q)) + q / c_k:

    one pass over the state and one sparse product (M's) per step instead of two."""
    c_m, c_k = effective_weights(dt, a, b, g, aR, bR)
    # on (u, v, a): the predictors, then the mass part p and the stiffness part q
    ah = np.array([1 / (b * dt**2), 1 / (b * dt), (0.5 - b) / b])
    vh = np.array([g / (b * dt), g / b - 1, g * dt * (0.5 - b) / b - dt * (1 - g)])
    rm = ah + (1 + a) * aR * vh + np.array([0.0, a * aR, 0.0])
    rk = (1 + a) * bR * vh + np.array([a, a * bR, 0.0])
    uva = np.array([[1.0, 0.0, 0.0], [g / (b * dt), 0.0, -1.0], [1 / (b * dt**2), -1.0, 0.0]])
    rows = np.vstack([ah, vh, rm - c_m / c_k * rk, rk / c_k])
    return rows @ uva  # on (u, ahat, vhat)
