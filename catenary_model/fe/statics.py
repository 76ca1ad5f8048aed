"""Static initial configuration of a catenary design (paper Sec. 2, ref. [19]).

Small-displacement statics of tensioned Euler-Bernoulli beams (Hermite cubic elements with
bending and geometric stiffness) under gravity:

1. the contact wire with its design height imposed at every dropper (with the pre-sag) and
   at every support: the steady arm's registration is set so that the wire is at the design
   height there, and it carries the static reaction (dynamically the hinged arm only adds
   its mass). The reactions at the droppers are the dropper forces;
2. the stitch wires (tensioned strings fixed at the support, attached to the messenger at
   their ends) carrying the droppers within them, and the messenger (fixed at the
   supports) carrying the other droppers and the stitch wires' end loads;
3. the dropper lengths = the height of what carries them minus the contact wire's.

Returns the wires' shapes, every dropper's length and static tension, and z0(x) over a span.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..analytic.profile import HeightProfile
from .design import G, CatenaryDesign, DesignError
from .elements import DEFAULT_MESH_SIZE, beam_load, beam_stiffness, hermite, interpolate, line_mesh

__all__ = ["TensionedBeam", "InitialConfiguration", "initial_configuration", "stitch_spans"]


@dataclass
class TensionedBeam:
    """A tensioned beam on given node positions: assembly (COO then CSR) and a solve with
    prescribed nodal displacements (condensed out)."""

    x: np.ndarray  # node positions [m], increasing
    EI: float
    T: float
    q: float  # uniform load [N/m] (> 0 upward)

    def assemble(self):
        """(K, f) of the beam; assembled once (the instance is immutable) and reused."""
        cached = self.__dict__.get("_assembled")
        if cached is not None:
            return cached[0], cached[1].copy()
        x = np.asarray(self.x, dtype=float)
        n = x.size
        rows, cols, vals = [], [], []
        f = np.zeros(2 * n)
        for e, l in enumerate(np.diff(x)):
            dofs = np.array([2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3])
            k = beam_stiffness(l, self.EI, self.T)
            rows.append(np.repeat(dofs, 4))
            cols.append(np.tile(dofs, 4))
            vals.append(k.ravel())
            f[dofs] += beam_load(l, self.q)
        K = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(2 * n, 2 * n)).tocsr()
        object.__setattr__(self, "_assembled", (K, f.copy()))
        return K, f

    def solve(self, fixed_nodes, fixed_values, point_loads=None, springs=None):
        """Displacements w at the nodes and reactions at the fixed nodes [N] (> 0: the support
        pushes the beam up). ``point_loads``: {node: force [N] (> 0 up)}; ``springs``:
        {node: (stiffness [N/m], rest height [m])}."""
        K, f = self.assemble()
        for node, F in (point_loads or {}).items():
            f[2 * node] += F
        if springs:
            ks = np.zeros(K.shape[0])
            for node, (k, z_rest) in springs.items():
                ks[2 * node] += k
                f[2 * node] += k * z_rest
            K = K + sp.diags(ks)
        n_dof = K.shape[0]
        fixed = np.asarray(fixed_nodes, dtype=int) * 2
        u = np.zeros(n_dof)
        u[fixed] = fixed_values
        free = np.setdiff1d(np.arange(n_dof), fixed)
        rhs = f[free] - K[free][:, fixed] @ u[fixed]
        u[free] = spla.spsolve(K[free][:, free].tocsc(), rhs)
        reactions = K[fixed] @ u - f[fixed]
        return u[0::2], u[1::2], reactions


@dataclass(frozen=True)
class InitialConfiguration:
    """Static equilibrium of a design under gravity (heights in m, forces in N)."""

    x: np.ndarray  # node positions along the line
    z_contact: np.ndarray  # contact-wire height at the nodes
    slope_contact: np.ndarray  # its slope at the nodes (the Hermite rotation dofs)
    z_messenger: np.ndarray  # messenger height at the nodes
    dropper_x: np.ndarray  # positions of all droppers
    dropper_length: np.ndarray
    dropper_tension: np.ndarray  # static tension (> 0: in tension)
    support_force: np.ndarray  # upward static force of each steady arm (end anchors) on the contact wire
    support_x: np.ndarray
    span_length: float
    span_index: int  # the span whose height is given as z0 (the middle one)
    stitch_shapes: tuple = ()  # (x, z) arrays of every stitch wire [m]

    def contact_height(self, xq) -> np.ndarray:
        """Contact-wire height at positions xq [m]: the elements' own cubic (Hermite) shapes."""
        xq = np.asarray(xq, dtype=float)
        if xq.size <= 2:  # the contact points of a time step: scalar arithmetic is faster
            return np.array([self._height_at(float(v)) for v in xq.ravel()]).reshape(xq.shape)
        return interpolate(self.x, self.z_contact, self.slope_contact, xq)

    def _height_at(self, x: float) -> float:
        x_ = self.x
        e = min(max(int(np.searchsorted(x_, x, side="right")) - 1, 0), x_.size - 2)
        x0 = float(x_[e])
        l = float(x_[e + 1]) - x0
        N1, N2, N3, N4 = hermite((x - x0) / l, l)
        return (N1 * float(self.z_contact[e]) + N2 * float(self.slope_contact[e])
                + N3 * float(self.z_contact[e + 1]) + N4 * float(self.slope_contact[e + 1]))

    def write(self, out_dir) -> list[str]:
        """Write the configuration as CSV files into ``out_dir``: ``wires.csv`` (x and the
        contact-wire and messenger heights at the nodes), ``stitch_wires.csv`` (x and height of
        every stitch wire, numbered), ``droppers.csv`` (x, length, static tension). Returns
        the file names."""
        from pathlib import Path
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        np.savetxt(out / "wires.csv", np.column_stack([self.x, self.z_contact, self.z_messenger]),
                   delimiter=",", header="x_m,z_contact_m,z_messenger_m", comments="", fmt="%.9g")
        names = ["wires.csv"]
        if self.stitch_shapes:
            rows = np.vstack([np.column_stack([np.full(x.size, i + 1), x, z])
                              for i, (x, z) in enumerate(self.stitch_shapes)])
            np.savetxt(out / "stitch_wires.csv", rows, delimiter=",", header="stitch_wire,x_m,z_m",
                       comments="", fmt=["%d", "%.9g", "%.9g"])
            names.append("stitch_wires.csv")
        np.savetxt(out / "droppers.csv", np.column_stack([self.dropper_x, self.dropper_length,
                                                          self.dropper_tension]),
                   delimiter=",", header="x_m,length_m,tension_N", comments="", fmt="%.9g")
        return names + ["droppers.csv"]

    def z0_profile(self, samples: int = 1040) -> HeightProfile:
        """z0(x) over the middle span on ``samples`` uniform points from its start (endpoint
        excluded), positions from the start of the span."""
        a = self.support_x[self.span_index]
        xs = self.span_length * np.arange(samples) / samples
        return HeightProfile(xs, self.contact_height(a + xs), self.span_length)


def stitch_spans(design: CatenaryDesign, supports: np.ndarray, dpos: np.ndarray):
    """For every support with a stitch wire: (support x, indices of the droppers it carries,
    its start x, its end x), the ends clipped to the line."""
    st = design.stitch_wire
    if st is None:
        return []
    out = []
    for s0 in supports:
        near = np.flatnonzero(np.abs(dpos - s0) < st.length / 2)
        if near.size:
            out.append((s0, near, max(0.0, s0 - st.length / 2), min(supports[-1], s0 + st.length / 2)))
    return out


def initial_configuration(design: CatenaryDesign, mesh_size: float = DEFAULT_MESH_SIZE) -> InitialConfiguration:
    """Solve the static initial configuration (see the module docstring) on a mesh of
    element length <= ``mesh_size`` [m]."""
    if design.messenger is None or design.droppers is None:
        raise DesignError(f"design '{design.name}' has no messenger and droppers: its contact wire "
                          "rests on a foundation and needs no initial configuration")
    L, n_sp = design.span_length, design.spans
    supports = L * np.arange(n_sp + 1)
    dpos = np.concatenate([s + np.asarray(design.droppers.positions) for s in supports[:-1]])
    stitch = design.stitch_wire
    ends = []
    if stitch is not None:
        ends = np.concatenate([supports - stitch.length / 2, supports + stitch.length / 2])
        ends = ends[(ends > 0) & (ends < supports[-1])]
    x = line_mesh(np.concatenate([supports, dpos, ends]), mesh_size)
    node = {round(v, 9): i for i, v in enumerate(x)}
    idx = lambda v: node[round(v, 9)]  # noqa: E731
    h = design.contact_wire_height
    # design heights at the droppers: parabolic pre-sag between the supports
    s = (dpos - supports[np.searchsorted(supports, dpos) - 1]) / L
    z_design = h - 4 * design.presag * s * (1 - s)
    clamp_c = design.droppers.clamp_mass_contact * G
    clamp_m = design.droppers.clamp_mass_messenger * G
    # 1. contact wire: design heights imposed at the supports and the droppers; the clamps
    #    hang on it
    cw = design.contact_wire
    beam = TensionedBeam(x, cw.EI, cw.T, -cw.mass_per_length * G)
    fixed = [idx(v) for v in supports] + [idx(v) for v in dpos]
    values = np.concatenate([np.full(supports.size, h), z_design])
    loads = {idx(v): -clamp_c for v in dpos}
    w_c, slope_c, R = beam.solve(fixed, values, loads)
    support_force = R[: supports.size]
    F_drop = R[supports.size:]  # upward pull of each dropper on the contact wire
    # a dropper's own weight (length taken as the system height: ~1 N of ~100 N), half at each end
    carried = np.zeros(dpos.size, dtype=bool)
    w_dropper = design.droppers.mass_per_length * G * design.system_height
    # 2. stitch wires carry the droppers within them; the messenger the others
    mw = design.messenger
    top = h + design.system_height
    z_carrier = np.full(dpos.size, np.nan)
    spans_st = stitch_spans(design, supports, dpos) if stitch is not None else []
    for _, near, _, _ in spans_st:
        carried[near] = True
    direct = {}  # the droppers the messenger carries itself
    for j in np.flatnonzero(~carried):
        direct[idx(dpos[j])] = direct.get(idx(dpos[j]), 0.0) - (F_drop[j] + 0.5 * w_dropper + clamp_m)
    mb = TensionedBeam(x, mw.EI, mw.T, -mw.mass_per_length * G)
    # The stitch wires hang from the messenger at their ends, so where their ends are depends on
    # the messenger's sag (some 0.3 m over half a stitch wire) and what they load the messenger
    # with on where their ends are (a height difference tilts a 3.5 kN wire): iterated to
    # consistency, from the ends at the support height.
    z_end: dict[float, float] = {}
    stitch_xz: list = []
    beams = {}
    for _ in range(100):
        m_loads = dict(direct)
        stitch_xz = []
        for s0, near, a, b in spans_st:
            if s0 not in beams:
                xs = line_mesh(np.concatenate([[a, s0, b], dpos[near]]), mesh_size)
                beams[s0] = (xs, {round(v, 9): i for i, v in enumerate(xs)},
                             TensionedBeam(xs, 0.0, stitch.T, -stitch.mass_per_length * G))
            xs, sn, sw = beams[s0]
            pl = {sn[round(dpos[j], 9)]: -(F_drop[j] + 0.5 * w_dropper + clamp_m) for j in near}
            pts = sorted({round(v, 9) for v in (a, s0, b)})  # a support at the line's end is an end
            zs = [top if (v == round(s0, 9) or v in (0.0, round(supports[-1], 9))) else z_end.get(v, top)
                  for v in pts]
            ws, _, Rs = sw.solve([sn[v] for v in pts], np.array(zs), pl)
            stitch_xz.append((xs, ws))
            for j in near:
                z_carrier[j] = ws[sn[round(dpos[j], 9)]]
            for v, r in zip(pts, Rs):
                if v != round(s0, 9) and 0.0 < v < supports[-1]:  # on the messenger
                    m_loads[idx(v)] = m_loads.get(idx(v), 0.0) - r
        w_m, _, _ = mb.solve([idx(v) for v in supports], np.full(supports.size, top), m_loads)
        new = {round(v, 9): float(w_m[idx(v)]) for _, _, a, b in spans_st for v in (a, b)
               if 0.0 < v < supports[-1]}
        change = max((abs(new[v] - z_end.get(v, top)) for v in new), default=0.0)
        z_end = new
        if change < 1e-11:
            break
    else:
        raise DesignError(f"design '{design.name}': the stitch wires and the messenger do not settle "
                          "to one static shape")
    for j in np.flatnonzero(~carried):
        z_carrier[j] = w_m[idx(dpos[j])]
    length = z_carrier - z_design
    tension = F_drop + 0.5 * w_dropper
    if np.any(length <= 0):
        j = int(np.argmin(length))
        raise DesignError(f"design '{design.name}': dropper at x = {dpos[j]:g} m would have length "
                          f"{length[j]:.3f} m: the messenger lies below the contact wire there")
    if np.any(tension <= 0):
        j = int(np.argmin(tension))
        raise DesignError(f"design '{design.name}': dropper at x = {dpos[j]:g} m would push "
                          f"({tension[j]:.1f} N): the design heights cannot be held by droppers")
    return InitialConfiguration(x=x, z_contact=w_c, slope_contact=slope_c, z_messenger=w_m, dropper_x=dpos,
                                dropper_length=length, dropper_tension=tension, support_force=support_force,
                                support_x=supports, span_length=L, span_index=n_sp // 2,
                                stitch_shapes=tuple(stitch_xz))
