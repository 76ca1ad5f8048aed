"""Banded Cholesky factor of the FE catenary's effective matrix.

The FE dofs are ordered along the line, so K, M and the HHT matrix K_eff are narrow bands:
one banded factorisation per run, one banded triangular solve pair per step, and solves
restricted to a window of dofs for the local responses to point loads.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import cholesky_banded
from scipy.linalg.blas import dtbsv
from scipy.linalg.lapack import dpbtrs

from pcosim_base.stepping import StepError

__all__ = ["BandedCholesky"]


class BandedCholesky:
    """Cholesky factor of a symmetric positive definite matrix with a narrow band (the FE
    dofs are ordered along the line): one banded triangular solve pair per step."""

    def __init__(self, A):
        A = A.tocoo()
        low = A.row >= A.col
        bw = int(np.max(A.row[low] - A.col[low]))
        ab = np.zeros((bw + 1, A.shape[0]))
        ab[A.row[low] - A.col[low], A.col[low]] += A.data[low]
        self.bw = bw
        self.n = A.shape[0]
        self._cb = np.asfortranarray(cholesky_banded(ab, lower=True))
        self._dpbtrs, self._dtbsv = dpbtrs, dtbsv  # bound once: called every step

    def solve(self, b):
        """A^-1 b."""
        x, info = self._dpbtrs(self._cb, b, lower=1)
        if info != 0:
            raise StepError(f"banded solve failed (LAPACK info {info})")
        return x

    def local_solve(self, b: np.ndarray, i0: int, i1: int, j0: int | None = None) -> np.ndarray:
        """A^-1 b on dofs [i0, i1) through the global factor, for b (given on [i0, i1)) zero
        outside [j0, i1) (j0 >= i0, default i0): the forward solve from j0 is exact (the
        factor is lower triangular); both solves are cut at i1 and the backward one at i0,
        exact to the decay of A^-1 over the margins, which for the HHT matrix is a few
        elements (the mass term dominates it; see FEDynamics.window)."""
        j0 = i0 if j0 is None else j0
        x = np.zeros(i1 - i0)
        x[j0 - i0:] = self._dtbsv(self.bw, self._cb[:, j0:i1], b[j0 - i0:], lower=1, trans=0)
        return self._dtbsv(self.bw, self._cb[:, i0:i1], x, lower=1, trans=1)
