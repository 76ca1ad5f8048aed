"""Assembled finite-element model of a catenary about its static configuration .

Vertical motion of every wire as tensioned Euler-Bernoulli beams (Hermite cubics: bending,
geometric stiffness, consistent mass), droppers as vertical bars between the contact wire
and what carries them (messenger or stitch wire; tension-only in the dynamics), steady arms
as a mass (and a spring) at the contact wire over every support, clamp masses lumped,
messenger and stitch wires fixed at the supports (or the messenger on a vertical spring
there, the cantilever's flexibility, carrying the stitch wire's middle), wires anchored at
the first and last supports. Stiffness and mass are assembled as COO triplets then converted once to CSR.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .design import CatenaryDesign, DesignError
from .elements import DEFAULT_MESH_SIZE, beam_mass, beam_stiffness, line_mesh
from .statics import InitialConfiguration, initial_configuration, stitch_spans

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


class _Builder:
    def __init__(self):
        self.n = 0
        self.rows, self.cols, self.kv, self.mv = [], [], [], []
        self.fixed: set[int] = set()
        self.x_of: list[np.ndarray] = []

    def new(self, k: int, x=None) -> np.ndarray:
        out = np.arange(self.n, self.n + k)
        self.n += k
        self.x_of.append(np.zeros(k) if x is None else np.asarray(x, dtype=float))
        return out

    def add(self, dofs, k=None, m=None):
        dofs = np.asarray(dofs)
        nd = dofs.size
        self.rows.append(np.repeat(dofs, nd))
        self.cols.append(np.tile(dofs, nd))
        self.kv.append(np.zeros(nd * nd) if k is None else np.asarray(k, float).ravel())
        self.mv.append(np.zeros(nd * nd) if m is None else np.asarray(m, float).ravel())

    def wire(self, x, EI, T, mpl, w_dofs, r_dofs, linear=False):
        """Tensioned beam elements; returns each element's (left, right) slope dofs. Without
        bending stiffness (a string) the slopes are released element by element: the exact
        solution has a kink at every point load, which shared (C1) slopes cannot follow.
        ``linear``: a string as 2-node elements: tension T / l, exact for point loads at the
        nodes, one dof per node (the band of the assembled matrices stays narrow), and the
        averaged mass m l / 12 [[5, 1], [1, 5]] (half consistent, half lumped), whose
        dispersion error is O((kh)^4) instead of the consistent mass's O((kh)^2), so the
        contact-force sigma follows the Hermite string's closely at the default mesh.
        Returns None (no slopes)."""
        n_el = x.size - 1
        if linear:
            if EI != 0.0:
                raise DesignError("linear elements are for strings (EI = 0)")
            self.fixed.update(int(r) for r in r_dofs)
            for e, l in enumerate(np.diff(x)):
                self.add([w_dofs[e], w_dofs[e + 1]], T / l * np.array([[1.0, -1.0], [-1.0, 1.0]]),
                         mpl * l / 12 * np.array([[5.0, 1.0], [1.0, 5.0]]))
            return None
        if EI == 0.0:
            pairs = self.new(2 * n_el, np.repeat(x, 2)[1:-1]).reshape(n_el, 2)
            self.fixed.update(int(r) for r in r_dofs)  # the shared slopes are not used
        else:
            pairs = np.column_stack([r_dofs[:-1], r_dofs[1:]])
        for e, l in enumerate(np.diff(x)):
            d = [w_dofs[e], pairs[e, 0], w_dofs[e + 1], pairs[e, 1]]
            self.add(d, beam_stiffness(l, EI, T), beam_mass(l, mpl))
        return pairs

    def matrices(self):
        r, c = np.concatenate(self.rows), np.concatenate(self.cols)
        K = sp.coo_matrix((np.concatenate(self.kv), (r, c)), shape=(self.n, self.n)).tocsr()
        M = sp.coo_matrix((np.concatenate(self.mv), (r, c)), shape=(self.n, self.n)).tocsr()
        keep = np.setdiff1d(np.arange(self.n), sorted(self.fixed))
        # free dofs ordered along the line: the matrices become narrow bands
        xd = np.concatenate(self.x_of)
        keep = keep[np.argsort(xd[keep], kind="stable")]
        new_index = -np.ones(self.n, dtype=int)
        new_index[keep] = np.arange(keep.size)
        self.dof_x = xd[keep]
        return K[keep][:, keep].tocsr(), M[keep][:, keep].tocsr(), new_index


def assemble(design: CatenaryDesign, mesh_size: float = DEFAULT_MESH_SIZE,
             config: InitialConfiguration | None = None) -> FEModel:
    """Build K and M of the design about its initial configuration (element length <= mesh_size)."""
    if design.messenger is None:
        return _assemble_on_foundation(design, mesh_size)
    conf = config or initial_configuration(design, mesh_size)
    supports = conf.support_x
    dpos = conf.dropper_x
    stitch = design.stitch_wire
    carried = np.zeros(dpos.size, dtype=bool)
    b = _Builder()
    # contact wire
    xc = conf.x
    wc, rc = b.new(xc.size, xc), b.new(xc.size, xc)
    cw = design.contact_wire
    rot_c = b.wire(xc, cw.EI, cw.T, cw.mass_per_length, wc, rc)
    nc = {round(v, 9): i for i, v in enumerate(xc)}
    b.fixed.update({int(wc[0]), int(wc[-1])})  # anchored at the first and last supports
    for s0 in supports[1:-1]:  # steady arms
        i = nc[round(s0, 9)]
        b.add([wc[i]], [[design.steady_arm.stiffness]], [[design.steady_arm.mass]])
    # messenger (its own mesh: supports, the droppers it carries, the stitch-wire ends)
    mw = design.messenger
    ends = []
    if stitch is not None:
        for s0 in supports:
            near = np.abs(dpos - s0) < stitch.length / 2
            carried |= near
            ends += [s0 - stitch.length / 2, s0 + stitch.length / 2]
    ends = np.array([e for e in ends if 0 < e < supports[-1]])
    xm = line_mesh(np.concatenate([supports, dpos[~carried], ends]), mesh_size)
    wm, rm = b.new(xm.size, xm), b.new(xm.size, xm)
    b.wire(xm, mw.EI, mw.T, mw.mass_per_length, wm, rm)
    nm = {round(v, 9): i for i, v in enumerate(xm)}
    k_sup = design.messenger_support_stiffness
    support_dof = {round(s0, 9): int(wm[nm[round(s0, 9)]]) for s0 in supports[1:-1]}
    b.fixed.update(int(wm[nm[round(s0, 9)]]) for s0 in (supports[0], supports[-1]))  # anchored
    if np.isinf(k_sup):  # rigid supports
        b.fixed.update(support_dof.values())
    else:  # the cantilever's vertical flexibility: a spring under the messenger, pre-loaded
        for d in support_dof.values():  # so the static configuration is unchanged
            b.add([d], [[k_sup]], None)
    carrier = np.full(dpos.size, -1)
    for j in np.flatnonzero(~carried):
        carrier[j] = wm[nm[round(dpos[j], 9)]]
    # stitch wires: fixed at the support, their ends tied to the messenger
    if stitch is not None:
        for s0, near, a, e in stitch_spans(design, supports, dpos):
            xs = line_mesh(np.concatenate([[a, s0, e], dpos[near]]), mesh_size)
            ws, rs = b.new(xs.size, xs), b.new(xs.size, xs)
            ns = {round(v, 9): i for i, v in enumerate(xs)}
            for v in (a, e):  # tie: the stitch wire's end moves with the messenger there
                i = ns[round(v, 9)]
                if 0 < v < supports[-1]:
                    b.fixed.add(int(ws[i]))  # the dof given up for the messenger's
                    ws[i] = wm[nm[round(v, 9)]]
                else:
                    b.fixed.add(int(ws[i]))
            i0 = ns[round(s0, 9)]
            b.fixed.add(int(ws[i0]))  # hung at the support: moves with the messenger there
            if not np.isinf(k_sup) and round(s0, 9) in support_dof:
                ws[i0] = support_dof[round(s0, 9)]
            b.wire(xs, 0.0, stitch.T, stitch.mass_per_length, ws, rs, linear=True)
            for j in near:
                carrier[j] = ws[ns[round(dpos[j], 9)]]
    # droppers: vertical bars, k = EA / l (or the given stiffness); masses lumped at the ends
    dr = design.droppers
    k_d = np.full(dpos.size, dr.stiffness) if dr.stiffness else dr.EA / conf.dropper_length
    m_half = 0.5 * dr.mass_per_length * conf.dropper_length
    dd = np.empty((dpos.size, 2), dtype=int)
    for j, x in enumerate(dpos):
        c_dof = wc[nc[round(x, 9)]]
        t_dof = carrier[j]
        b.add([c_dof, t_dof], k_d[j] * np.array([[1, -1], [-1, 1]]),
              np.diag([m_half[j] + dr.clamp_mass_contact, m_half[j] + dr.clamp_mass_messenger]))
        dd[j] = (c_dof, t_dof)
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
    for e, l in enumerate(np.diff(x)):
        b.add([w[e], rot[e, 0], w[e + 1], rot[e, 1]], beam_mass(l, design.foundation.stiffness), None)
    b.fixed.update({int(w[0]), int(w[-1])})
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

