"""The finite elements of the catenary: the Hermite cubic basis of a tensioned
Euler-Bernoulli beam element and its matrices, and the line mesh.

An element has the dofs (w1, w1', w2, w2') at its ends; the shape functions below give the
displacement inside it, the element matrices follow from them (consistent formulation).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pcosim_base import ParameterError

__all__ = ["hermite", "interpolate", "beam_stiffness", "beam_mass", "beam_load", "line_mesh",
           "LineMesh", "mesh_lines", "node_index", "subdivisions", "element_count", "element_triplets",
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


# The Hermite element matrices are C * (s s^T) with s = (1, l, 1, l): entry (i, j) carries
# l to the power of the slope dofs among i, j. The integer tables C below, scaled by l.
_BENDING = np.array([[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]], dtype=float)
_GEOMETRIC = np.array([[36, 3, -36, 3], [3, 4, -3, -1], [-36, -3, 36, -3], [3, -1, -3, 4]], dtype=float)
_MASS = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22], [-13, -3, -22, 4]], dtype=float)


def _length_powers(l: np.ndarray) -> np.ndarray:
    """s_i s_j with s = (1, l, 1, l), shape l.shape + (4, 4)."""
    one = np.ones_like(l)
    s = np.stack([one, l, one, l], axis=-1)
    return s[..., :, None] * s[..., None, :]


def _per_element(c, l: np.ndarray) -> np.ndarray:
    """A coefficient (scalar or one per element) broadcast against element matrices."""
    return np.broadcast_to(c, l.shape)[..., None, None]


def beam_stiffness(l, EI, T) -> np.ndarray:
    """4x4 stiffness of a tensioned Euler-Bernoulli beam element, dofs (w1, w1', w2, w2'):
    bending EI/l^3 [...] plus geometric T/(30 l) [...] (the consistent Hermite matrices).

    ``l`` [m] a float (one 4x4 matrix) or an array of element lengths (shape l.shape + (4, 4));
    ``EI`` [N m^2] and ``T`` [N] floats or one per element."""
    l = np.asarray(l, dtype=float)
    S = _length_powers(l)
    k = _BENDING * S
    k *= _per_element(EI / l**3, l)
    S *= _GEOMETRIC
    S *= _per_element(T / (30 * l), l)
    k += S
    return k


def beam_mass(l, m) -> np.ndarray:
    """Consistent 4x4 mass of a Hermite beam element of mass per length m [kg/m]; ``l`` [m]
    (and ``m``) a float or one per element, as in :func:`beam_stiffness`."""
    l = np.asarray(l, dtype=float)
    S = _length_powers(l)
    S *= _MASS
    S *= _per_element(m * l / 420, l)
    return S


def beam_load(l, q) -> np.ndarray:
    """Consistent nodal load of a uniform load q [N/m] on an element of length l [m]; shape
    l.shape + (4,) for an array of lengths."""
    l = np.asarray(l, dtype=float)
    return np.broadcast_to(q * l, l.shape)[..., None] * np.stack(
        [np.full_like(l, 0.5), l / 12, np.full_like(l, 0.5), -l / 12], axis=-1)


def element_triplets(dofs: np.ndarray, mats) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """COO (rows, cols, values) of element matrices ``mats`` (n_el, k, k), or one (k, k) for
    all, on the elements' ``dofs`` (n_el, k): element after element, each row by row."""
    n_el, k = dofs.shape
    return (np.repeat(dofs, k, axis=1).ravel(), np.tile(dofs, (1, k)).ravel(),
            np.broadcast_to(mats, (n_el, k, k)).ravel())


def check_mesh_size(mesh_size, name: str = "mesh_size") -> float:
    """``mesh_size`` [m] as a float if inside :data:`MESH_SIZE_RANGE`, else :class:`ParameterError`
    naming ``name`` (e.g. the command-line flag)."""
    lo, hi = MESH_SIZE_RANGE
    m = float(mesh_size)
    if not (math.isfinite(m) and lo <= m <= hi):
        raise ParameterError(f"{name} must be in [{lo:g}, {hi:g}] m (got {m:g})")
    return m


def subdivisions(lengths, h: float) -> np.ndarray:
    """Elements of length <= h [m] on intervals of the given lengths [m]: at least one each."""
    return np.maximum(1, np.ceil(np.asarray(lengths, dtype=float) / h - 1e-9)).astype(np.int64)


def element_count(points, h: float) -> int:
    """Elements :func:`line_mesh` makes between the special points (without making them)."""
    return int(subdivisions(np.diff(np.unique(np.round(points, 9))), h).sum())


@dataclass(frozen=True)
class LineMesh:
    """Nodes of one or several lines, line after line, and where the given points are."""

    x: np.ndarray  # node positions [m], increasing within each line
    line: np.ndarray  # the line of every node
    point_node: np.ndarray  # the node at each given point

    @property
    def joined(self) -> np.ndarray:
        """(n_nodes - 1,) whether nodes i and i + 1 are the ends of one element."""
        return self.line[1:] == self.line[:-1]


def mesh_lines(points, h: float, line=None) -> LineMesh:
    """Nodes at every special point (rounded to 1 nm), elements no longer than h [m] between
    them; ``line`` (one per point, default all 0): several lines meshed at once, in the order
    of their numbers, with no element from one to the next."""
    p = np.round(np.asarray(points, dtype=float), 9)
    line = np.zeros(p.size, dtype=np.int64) if line is None else np.asarray(line, dtype=np.int64)
    order = np.lexsort((p, line))
    ps, ls = p[order], line[order]
    first = np.ones(p.size, dtype=bool)  # the first of equal points
    first[1:] = (ps[1:] != ps[:-1]) | (ls[1:] != ls[:-1])
    pu, lu = ps[first], ls[first]
    same = lu[1:] == lu[:-1]  # an interval to subdivide (else the next line's first node)
    k = np.ones(pu.size, dtype=np.int64)  # nodes ending at each unique point
    k[1:][same] = subdivisions(pu[1:][same] - pu[:-1][same], h)
    start = np.concatenate([pu[:1], np.where(same, pu[:-1], pu[1:])])
    width = np.concatenate([[0.0], np.where(same, pu[1:] - pu[:-1], 0.0)])
    last = np.cumsum(k) - 1  # the node at each unique point
    j = np.arange(1, last[-1] + 2) - np.repeat(last + 1 - k, k)  # 1..k within each interval
    x = np.repeat(start, k) + np.repeat(width, k) * j / np.repeat(k, k)
    point_node = np.empty(p.size, dtype=np.int64)
    point_node[order] = last[np.cumsum(first) - 1]
    return LineMesh(x, np.repeat(lu, k), point_node)


def line_mesh(points: np.ndarray, h: float) -> np.ndarray:
    """Nodes at every special point, elements no longer than h [m] between them."""
    return mesh_lines(points, h).x


def node_index(x_nodes: np.ndarray, xq) -> np.ndarray:
    """Index of the node at each position ``xq`` [m] of a mesh with increasing nodes (a node
    within 1 um of every position: the mesh has one at every special point)."""
    xq = np.asarray(xq, dtype=float)
    i = np.clip(np.searchsorted(x_nodes, xq), 1, x_nodes.size - 1)
    i = np.where(np.abs(x_nodes[i - 1] - xq) <= np.abs(x_nodes[i] - xq), i - 1, i)
    if xq.size and np.max(np.abs(x_nodes[i] - xq)) > 1e-6:
        raise RuntimeError("node_index: a position has no node of the mesh")
    return i
