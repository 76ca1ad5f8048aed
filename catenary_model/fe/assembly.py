"""Assembled finite-element model of a catenary about its static configuration .

Vertical motion of every wire as tensioned Euler-Bernoulli beams (Hermite cubics: bending,
geometric stiffness, consistent mass), droppers as vertical bars between the contact wire
and what carries them (messenger or stitch wire; tension-only in the dynamics), steady arms
as a mass (and a spring) at the contact wire over every support, clamp masses lumped,
messenger and stitch wires fixed at the supports (or the messenger on a vertical spring
there, the cantilever's flexibility, carrying the stitch wire's middle), wires anchored at
the first and last supports. Stiffness and mass are assembled as COO triplets of all elements
of a kind at once (their matrices broadcast over the element lengths), converted once to CSR.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .design import CatenaryDesign, DesignError, check_size
from .elements import (DEFAULT_MESH_SIZE, beam_mass, beam_stiffness, element_triplets, line_mesh, mesh_lines,
                       node_index)
from .statics import InitialConfiguration, initial_configuration, stitch_wires

__all__ = ["FEModel", "assemble", "vertical_stiffness", "span_nodes", "span_stiffness"]


@dataclass
class FEModel:
    """K, M (CSR, free dofs only), the dof of every contact-wire node, the droppers."""

    design: CatenaryDesign
    config: InitialConfiguration
    K: sp.csr_matrix
    M: sp.csr_matrix
    x_contact: np.ndarray  # contact-wire node positions [m]
    contact_dof: np.ndarray  # free-dof index of each contact-wire node's w (-1 if fixed)
    contact_rot_dof: np.ndarray  # (n_elements, 2): free-dof index of each element's end slopes
    dropper_dofs: np.ndarray  # (n_droppers, 2): (contact dof, carrier dof), -1 if fixed
    dropper_k: np.ndarray  # axial stiffness of each dropper [N/m]
    dof_x: np.ndarray  # position along the line of every free dof [m], non-decreasing

    @property
    def n_dof(self) -> int:
        return self.K.shape[0]


_INDEX = np.int32  # dof indices in the triplets: the size limits keep them far below 2^31
_BAR = np.array([[1.0, -1.0], [-1.0, 1.0]])  # a spring between two dofs, per unit stiffness
_AVG_MASS = np.array([[5.0, 1.0], [1.0, 5.0]])  # the averaged 2-node mass, per m l / 12


class _Builder:
    """The dofs, the COO triplets of K and M and the fixed dofs of a model being built."""

    def __init__(self):
        self.n = 0
        self.rows, self.cols, self.kv, self.mv = [], [], [], []
        self.fixed: list[np.ndarray] = []
        self.x_of: list[np.ndarray] = []

    def new(self, k: int, x=None) -> np.ndarray:
        out = np.arange(self.n, self.n + k)
        self.n += k
        self.x_of.append(np.zeros(k) if x is None else np.asarray(x, dtype=float))
        return out

    def fix(self, dofs) -> None:
        self.fixed.append(np.asarray(dofs, dtype=np.int64).ravel())

    def add(self, dofs, k=None, m=None) -> None:
        """Element matrices k and m ((n_el, nd, nd), or one (nd, nd) for all; None: zero) on
        the dofs (n_el, nd) of n_el elements."""
        dofs = np.asarray(dofs).astype(_INDEX)
        zero = np.zeros((dofs.shape[1], dofs.shape[1]))
        r, c, kv = element_triplets(dofs, zero if k is None else np.asarray(k, dtype=float))
        self.rows.append(r)
        self.cols.append(c)
        self.kv.append(kv)
        self.mv.append(element_triplets(dofs, zero if m is None else np.asarray(m, dtype=float))[2])

    def wire(self, x, EI, T, mpl, w_dofs, r_dofs, linear=False, joined=None):
        """Tensioned beam elements between the nodes x (all consecutive ones, or those where
        ``joined``); returns each element's (left, right) slope dofs. Without
        bending stiffness (a string) the slopes are released element by element: the exact
        solution has a kink at every point load, which shared (C1) slopes cannot follow.
        ``linear``: a string as 2-node elements: tension T / l, exact for point loads at the
        nodes, one dof per node (the band of the assembled matrices stays narrow), and the
        averaged mass m l / 12 [[5, 1], [1, 5]] (half consistent, half lumped), whose
        dispersion error is O((kh)^4) instead of the consistent mass's O((kh)^2), so the
        contact-force sigma follows the Hermite string's closely at the default mesh.
        Returns None (no slopes)."""
        e = np.arange(x.size - 1) if joined is None else np.flatnonzero(joined)
        l = x[e + 1] - x[e]
        if linear:
            if EI != 0.0:
                raise DesignError("linear elements are for strings (EI = 0)")
            self.fix(r_dofs)
            self.add(np.column_stack([w_dofs[e], w_dofs[e + 1]]), (T / l)[:, None, None] * _BAR,
                     (mpl * l / 12)[:, None, None] * _AVG_MASS)
            return None
        if EI == 0.0:
            pairs = self.new(2 * e.size, np.column_stack([x[e], x[e + 1]]).ravel()).reshape(-1, 2)
            self.fix(r_dofs)  # the shared slopes are not used
        else:
            pairs = np.column_stack([r_dofs[e], r_dofs[e + 1]])
        dofs = np.column_stack([w_dofs[e], pairs[:, 0], w_dofs[e + 1], pairs[:, 1]])
        self.add(dofs, beam_stiffness(l, EI, T), beam_mass(l, mpl))
        return pairs

    def matrices(self):
        """K and M on the free dofs, ordered along the line (the matrices become narrow
        bands), and the free index of every dof (-1: fixed)."""
        free = np.ones(self.n, dtype=bool)
        if self.fixed:
            free[np.concatenate(self.fixed)] = False
        keep = np.flatnonzero(free)
        xd = np.concatenate(self.x_of)
        keep = keep[np.argsort(xd[keep], kind="stable")]
        new_index = np.full(self.n, -1, dtype=_INDEX)
        new_index[keep] = np.arange(keep.size, dtype=_INDEX)
        self.dof_x = xd[keep]
        r, c = new_index[np.concatenate(self.rows)], new_index[np.concatenate(self.cols)]
        on = (r >= 0) & (c >= 0)
        r, c = r[on], c[on]
        shape = (keep.size, keep.size)
        K = sp.coo_matrix((np.concatenate(self.kv)[on], (r, c)), shape=shape).tocsr()
        M = sp.coo_matrix((np.concatenate(self.mv)[on], (r, c)), shape=shape).tocsr()
        return K, M, new_index.astype(np.int64)


def assemble(design: CatenaryDesign, mesh_size: float = DEFAULT_MESH_SIZE,
             config: InitialConfiguration | None = None) -> FEModel:
    """Build K and M of the design about its initial configuration (element length <= mesh_size).
    A design beyond the size limits (:func:`.design.check_size`) is refused before meshing."""
    check_size(design, mesh_size)
    if design.messenger is None:
        return _assemble_on_foundation(design, mesh_size)
    conf = config or initial_configuration(design, mesh_size)
    supports = conf.support_x
    dpos = conf.dropper_x
    stitch = design.stitch_wire
    b = _Builder()
    # contact wire
    xc = conf.x
    wc, rc = b.new(xc.size, xc), b.new(xc.size, xc)
    cw = design.contact_wire
    rot_c = b.wire(xc, cw.EI, cw.T, cw.mass_per_length, wc, rc)
    b.fix([wc[0], wc[-1]])  # anchored at the first and last supports
    arms = wc[node_index(xc, supports[1:-1])]  # steady arms
    b.add(arms[:, None], [[design.steady_arm.stiffness]], [[design.steady_arm.mass]])
    # messenger (its own mesh: supports, the droppers it carries, the stitch-wire ends)
    sw = stitch_wires(design, supports, dpos, mesh_size)
    direct = np.ones(dpos.size, dtype=bool) if sw is None else ~sw.carried
    ends = np.zeros(0)
    if stitch is not None:
        ends = np.concatenate([supports - stitch.length / 2, supports + stitch.length / 2])
        ends = ends[(ends > 0) & (ends < supports[-1])]
    mm = mesh_lines(np.concatenate([supports, dpos[direct], ends]), mesh_size)
    xm = mm.x
    wm, rm = b.new(xm.size, xm), b.new(xm.size, xm)
    mw = design.messenger
    b.wire(xm, mw.EI, mw.T, mw.mass_per_length, wm, rm)
    at_support = wm[mm.point_node[:supports.size]]
    k_sup = design.messenger_support_stiffness
    b.fix(at_support[[0, -1]])  # anchored
    if np.isinf(k_sup):  # rigid supports
        b.fix(at_support[1:-1])
    else:  # the cantilever's vertical flexibility: a spring under the messenger, pre-loaded
        b.add(at_support[1:-1, None], [[k_sup]], None)  # so the static configuration is unchanged
    carrier = np.full(dpos.size, -1, dtype=np.int64)
    carrier[direct] = wm[mm.point_node[supports.size:supports.size + np.count_nonzero(direct)]]
    # stitch wires: fixed at the support, their ends tied to the messenger
    if sw is not None:
        xs = sw.mesh.x
        ws, rs = b.new(xs.size, xs), b.new(xs.size, xs)
        b.fix(ws[sw.end_node])  # at the line's ends: fixed; inside it: given up for the messenger's
        b.fix(ws[sw.support_node])  # hung at the support: moves with the messenger there
        inner = sw.interior_ends(supports[-1])
        ws[sw.end_node[inner]] = wm[node_index(xm, sw.ends[inner])]  # tie: moves with the messenger
        if not np.isinf(k_sup):
            on_arm = (sw.support_x > 0) & (sw.support_x < supports[-1])
            ws[sw.support_node[on_arm]] = wm[node_index(xm, sw.support_x[on_arm])]
        b.wire(xs, 0.0, stitch.T, stitch.mass_per_length, ws, rs, linear=True, joined=sw.mesh.joined)
        carrier[sw.carried] = ws[sw.dropper_node[sw.carried]]
    # droppers: vertical bars, k = EA / l (or the given stiffness); masses lumped at the ends
    dr = design.droppers
    k_d = np.full(dpos.size, dr.stiffness) if dr.stiffness else dr.EA / conf.dropper_length
    m_half = 0.5 * dr.mass_per_length * conf.dropper_length
    dd = np.column_stack([wc[node_index(xc, dpos)], carrier])
    m_d = np.zeros((dpos.size, 2, 2))
    m_d[:, 0, 0] = m_half + dr.clamp_mass_contact
    m_d[:, 1, 1] = m_half + dr.clamp_mass_messenger
    b.add(dd, k_d[:, None, None] * _BAR, m_d)
    K, M, new_index = b.matrices()
    return FEModel(design=design, config=conf, K=K, M=M, x_contact=xc, contact_dof=new_index[wc],
                   contact_rot_dof=new_index[rot_c], dropper_dofs=new_index[dd], dropper_k=k_d,
                   dof_x=b.dof_x)


def _assemble_on_foundation(design: CatenaryDesign, mesh_size: float) -> FEModel:
    """The contact wire alone on a continuous visco-elastic layer (the uniform_string preset:
    ASM2's Eq. 7 discretised), anchored at both ends. The layer's stiffness matrix is
    k * integral(N N^T): the consistent-mass pattern with k in place of mu."""
    if design.foundation is None:
        raise DesignError(f"design '{design.name}' has neither droppers nor a foundation")
    supports = design.span_length * np.arange(design.spans + 1)
    x = line_mesh(supports, mesh_size)
    b = _Builder()
    w, r = b.new(x.size, x), b.new(x.size, x)
    cw = design.contact_wire
    rot = b.wire(x, cw.EI, cw.T, cw.mass_per_length, w, r)
    b.add(np.column_stack([w[:-1], rot[:, 0], w[1:], rot[:, 1]]), beam_mass(np.diff(x), design.foundation.stiffness))
    b.fix([w[0], w[-1]])
    K, M, new_index = b.matrices()
    # the design height at the supports, a parabolic pre-sag between them (a profile z0 whose
    # span harmonics the closed form takes); the slope jumps at the supports (the nodes there
    # take the mean of its two values)
    L, h, p = design.span_length, design.contact_wire_height, design.presag
    s = np.clip((x - supports[np.clip(np.searchsorted(supports, x, side="right") - 1, 0, supports.size - 2)]) / L,
                0.0, 1.0)
    z = h - 4 * p * s * (1 - s)
    slope = np.where(np.isin(x, supports), 0.0, -4 * p * (1 - 2 * s) / L)  # at a support: the mean
    empty = np.zeros(0)
    conf = InitialConfiguration(x=x, z_contact=z, slope_contact=slope,
                                z_messenger=np.full(x.size, np.nan), dropper_x=empty, dropper_length=empty,
                                dropper_tension=empty, support_force=np.zeros(supports.size),
                                support_x=supports, span_length=design.span_length,
                                span_index=design.spans // 2)
    return FEModel(design=design, config=conf, K=K, M=M, x_contact=x, contact_dof=new_index[w],
                   contact_rot_dof=new_index[rot], dropper_dofs=np.zeros((0, 2), dtype=int),
                   dropper_k=empty, dof_x=b.dof_x)


def vertical_stiffness(model: FEModel, x) -> np.ndarray:
    """Static vertical stiffness k_z = F / w of the contact wire under a point force at each
    position x [m] (contact-wire nodes), all droppers in tension [N/m]."""
    x = np.atleast_1d(np.asarray(x, dtype=float))
    xc = model.x_contact
    idx = np.clip(np.searchsorted(xc, x), 1, xc.size - 1)
    idx = np.where(np.abs(xc[idx - 1] - x) < np.abs(xc[idx] - x), idx - 1, idx)  # the nearest node
    if not np.allclose(xc[idx], x, atol=1e-6):
        raise DesignError("vertical_stiffness: the positions must be contact-wire nodes")
    dofs = model.contact_dof[idx]
    if np.any(dofs < 0):
        raise DesignError("vertical_stiffness: a position is at a fixed node (an anchor)")
    lu = spla.splu(model.K.tocsc())
    rhs = np.zeros((model.n_dof, dofs.size))
    rhs[dofs, np.arange(dofs.size)] = 1.0
    w = lu.solve(rhs)
    return 1.0 / w[dofs, np.arange(dofs.size)]


def span_nodes(model: FEModel, index: int | None = None) -> tuple[float, np.ndarray]:
    """Start x [m] of span ``index`` (default: the middle one, ``config.span_index``) and the
    contact-wire nodes in it, both supports included."""
    conf = model.config
    a = float(conf.support_x[conf.span_index if index is None else index])
    xc = model.x_contact
    return a, xc[(xc >= a - 1e-9) & (xc <= a + conf.span_length + 1e-9)]


def span_stiffness(model: FEModel, index: int | None = None):
    """k_z along a span (Fig. 7, Eq. 31): (start x [m], the contact-wire nodes in it [m],
    k_z there [N/m], its mean over the span by the trapezoid rule [N/m])."""
    a, xs = span_nodes(model, index)
    kz = vertical_stiffness(model, xs)
    return a, xs, kz, float(np.trapezoid(kz, xs) / model.config.span_length)

