"""The finite elements of the catenary: the Hermite cubic basis of a tensioned
Euler-Bernoulli beam element and its matrices, and the line mesh.

An element has the dofs (w1, w1', w2, w2') at its ends; the shape functions below give the
displacement inside it, the element matrices follow from them (consistent formulation).
"""
from __future__ import annotations

import math

import numpy as np

from pantograph_model.base import ParameterError

__all__ = ["hermite", "interpolate", "beam_stiffness", "beam_mass", "beam_load", "line_mesh",
           "DEFAULT_MESH_SIZE", "MESH_SIZE_RANGE", "check_mesh_size"]

#: Default largest element length [m], chosen by convergence of the contact-force sigma and
#: of k_z on the seed line (the README gives the measured figures).
DEFAULT_MESH_SIZE = 0.5

#: Element lengths accepted [m], both ends included: finer than 1 cm makes millions of dofs
#: on a real line, coarser than 5 m misses the droppers' spacing.
MESH_SIZE_RANGE = (0.01, 5.0)


def hermite(s, l):
    """Hermite shape functions (N1, N2, N3, N4) of the dofs (w1, w1', w2, w2') at the local
    coordinate s in [0, 1] of an element of length l [m]; s and l floats or arrays."""
    s2 = s * s
    s3 = s2 * s
    return (2 * s3 - 3 * s2 + 1, l * (s3 - 2 * s2 + s), -2 * s3 + 3 * s2, l * (s3 - s2))


def interpolate(x_nodes: np.ndarray, w: np.ndarray, slope: np.ndarray, xq) -> np.ndarray:
    """The field of nodal values ``w`` and slopes ``slope`` at positions ``xq`` [m], by each
    element's own cubic (the Hermite shapes); positions beyond the ends use the end element."""
    xq = np.asarray(xq, dtype=float)
    e = np.clip(np.searchsorted(x_nodes, xq, side="right") - 1, 0, x_nodes.size - 2)
    l = x_nodes[e + 1] - x_nodes[e]
    N1, N2, N3, N4 = hermite((xq - x_nodes[e]) / l, l)
    return N1 * w[e] + N2 * slope[e] + N3 * w[e + 1] + N4 * slope[e + 1]


def beam_stiffness(l: float, EI: float, T: float) -> np.ndarray:
    """4x4 stiffness of a tensioned Euler-Bernoulli beam element, dofs (w1, w1', w2, w2'):
    bending EI/l^3 [...] plus geometric T/(30 l) [...] (the consistent Hermite matrices)."""
    kb = EI / l**3 * np.array([[12, 6 * l, -12, 6 * l], [6 * l, 4 * l**2, -6 * l, 2 * l**2],
                               [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l**2, -6 * l, 4 * l**2]])
    kg = T / (30 * l) * np.array([[36, 3 * l, -36, 3 * l], [3 * l, 4 * l**2, -3 * l, -l**2],
                                  [-36, -3 * l, 36, -3 * l], [3 * l, -l**2, -3 * l, 4 * l**2]])
    return kb + kg


def beam_mass(l: float, m: float) -> np.ndarray:
    """Consistent 4x4 mass of a Hermite beam element of mass per length m [kg/m]."""
    return m * l / 420 * np.array([[156, 22 * l, 54, -13 * l], [22 * l, 4 * l**2, 13 * l, -3 * l**2],
                                   [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l**2, -22 * l, 4 * l**2]])


def beam_load(l: float, q: float) -> np.ndarray:
    """Consistent nodal load of a uniform load q [N/m] on an element of length l."""
    return q * l * np.array([0.5, l / 12, 0.5, -l / 12])


def check_mesh_size(mesh_size, name: str = "mesh_size") -> float:
    """``mesh_size`` [m] as a float if inside :data:`MESH_SIZE_RANGE`, else :class:`ParameterError`
    naming ``name`` (e.g. the command-line flag)."""
    lo, hi = MESH_SIZE_RANGE
    m = float(mesh_size)
    if not (math.isfinite(m) and lo <= m <= hi):
        raise ParameterError(f"{name} must be in [{lo:g}, {hi:g}] m (got {m:g})")
    return m


def line_mesh(points: np.ndarray, h: float) -> np.ndarray:
    """Nodes at every special point, elements no longer than h [m] between them."""
    pts = np.unique(np.round(points, 9))
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        k = max(1, int(np.ceil((b - a) / h - 1e-9)))
        out.append(a + (b - a) * np.arange(1, k + 1) / k)
    return np.concatenate(out)
