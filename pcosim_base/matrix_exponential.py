"""The matrix exponential with numpy alone, by the algorithm of the native FMUs' ``pc_expm``
(``fmus/native/pcosim_linalg.c``), so that the Python and the C models discretise alike:
an exact diagonal balancing by powers of 2, kept where it lowers the 1-norm, then scaling and
squaring with a diagonal Padé approximant (Higham, "The scaling and squaring method for the
matrix exponential revisited", SIAM J. Matrix Anal. Appl. 26, 2005, Algorithm 2.3).

The lumped models need it for a few small matrices; importing ``scipy.linalg`` for them costs
a run more than all its other set-up together. The degree m of the approximant
r_m = q_m(A)^-1 p_m(A) is the least of 3, 5, 7, 9 whose bound theta_m on ||A||_1 keeps the
backward error under the unit roundoff; above theta_13 the matrix is scaled by 2^-s into
range, r_13 evaluated and squared s times. The balancing keeps the poorly scaled matrices of
mechanical systems (stiffness over mass beside unit velocity couplings) from being
overscaled, and their squarings from costing accuracy.
"""
from __future__ import annotations

from math import factorial, frexp

import numpy as np

__all__ = ["expm"]

# theta_m (Higham 2005, Table 2.3): the 1-norm up to which r_m is accurate to double precision
_THETA = {3: 1.495585217958292e-2, 5: 2.539398330063230e-1, 7: 9.504178996162932e-1,
          9: 2.097847961257068e0, 13: 5.371920351148152e0}

#: the balancing's scale factors stay within 2^-_BAL_MAX .. 2^_BAL_MAX
_BAL_MAX = 128


def _pade_coefficients(m: int) -> list[float]:
    """b_j of the numerator p_m(x) = sum b_j x^j, in integers: (2m - j)! / (j! (m - j)!), which
    is Higham's (2m - j)! m! / ((2m)! j! (m - j)!) times (2m)! / m! (so that b_m = 1)."""
    return [float(factorial(2 * m - j) // (factorial(j) * factorial(m - j))) for j in range(m + 1)]


_B = {m: _pade_coefficients(m) for m in _THETA}


def _norm1(A: np.ndarray) -> float:
    return float(np.abs(A).sum(axis=0).max())


def _balance(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(B, d): B = D^-1 A D with D = diag(d) powers of 2 (exact in binary floating point), the
    off-diagonal 1-norms of row and column i brought within a factor 2 of each other (the
    Parlett-Reinsch iteration, without permutations)."""
    B = A.copy()
    n = B.shape[0]
    d = np.ones(n)
    absB = np.abs(B)
    for _ in range(64):
        changed = False
        for i in range(n):
            c = float(absB[:, i].sum() - absB[i, i])
            r = float(absB[i, :].sum() - absB[i, i])
            if c == 0.0 or r == 0.0:
                continue
            s = c + r
            e = frexp(d[i])[1]
            f, k = 1.0, 0
            while c * f * f < 0.5 * r and e + k < _BAL_MAX:
                f *= 2.0
                k += 1
            while c * f * f >= 2.0 * r and e + k > -_BAL_MAX:
                f *= 0.5
                k -= 1
            if k != 0 and c * f + r / f < 0.95 * s:
                d[i] *= f
                B[i, :] /= f
                B[:, i] *= f
                absB[i, :] /= f
                absB[:, i] *= f
                changed = True
        if not changed:
            break
    return B, d


def _pade(A: np.ndarray, m: int) -> np.ndarray:
    """r_m(A) by its odd part U and even part V: r_m = (V - U)^-1 (V + U)."""
    b = _B[m]
    ident = np.eye(A.shape[0])
    A2 = A @ A
    if m == 13:
        A4 = A2 @ A2
        A6 = A4 @ A2
        U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * ident)
        V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * ident
    else:
        powers = [ident, A2]
        while len(powers) <= m // 2:
            powers.append(powers[-1] @ A2)
        U = A @ sum(b[2 * k + 1] * powers[k] for k in range(m // 2 + 1))
        V = sum(b[2 * k] * powers[k] for k in range(m // 2 + 1))
    return np.linalg.solve(V - U, V + U)


def _scaled_pade(A: np.ndarray) -> np.ndarray:
    """Higham's Algorithm 2.3."""
    norm = _norm1(A)
    for m in (3, 5, 7, 9):
        if norm <= _THETA[m]:
            return _pade(A, m)
    f, e = frexp(norm / _THETA[13])  # norm / theta_13 = f 2^e, f in [0.5, 1): s = ceil(log2(.))
    s = max(0, e - 1 if f == 0.5 else e)
    E = _pade(A * 2.0 ** -s, 13)
    for _ in range(s):
        E = E @ E
    return E


def expm(A) -> np.ndarray:
    """exp(A) of a real square matrix."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"expm needs a square matrix (got shape {A.shape})")
    if A.size == 0:
        return A.copy()
    if not np.all(np.isfinite(A)):
        raise ValueError("expm needs a finite matrix (got inf or nan entries)")
    B, d = _balance(A)
    if not _norm1(B) < _norm1(A):
        return _scaled_pade(A)
    return _scaled_pade(B) * (d[:, None] / d[None, :])  # exp(A) = D exp(D^-1 A D) D^-1, exact
