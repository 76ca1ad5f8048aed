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
3. the dropper lengths = the height of what carries them minus the contact wire's;
4. with installation errors of the dropper lengths (the design's ``tolerances``, or given):
   each dropper is cut to the length that gives step 3's length under step 3's tension,
   plus its error, so the contact-wire heights at the droppers are no longer imposed: they
   follow from the statics. The supports stay as in 1-2 (the steady arms, the messenger and
   the stitch wires at their design heights there). The wires, joined by the droppers as
   elastic bars whose rest lengths are longer by the errors, take the static response to the
   errors (:func:`length_error_response`), added to the configuration of 1-3: the statics
   are linear, so the sum is the equilibrium with the erroneous lengths (each bar's stiffness
   EA / length taken at its erroneous length). Every dropper's tension changes,
   the contact wire, the messenger and the stitch wires move at every dropper; errors that
   would slacken a dropper (tension only) are refused. Without errors nothing is added.

Returns the wires' shapes, every dropper's length and static tension, and z0(x) over a span.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..analytic.profile import HeightProfile
from .banded import BandedCholesky
from .design import G, CatenaryDesign, DesignError, check_size
from .elements import (DEFAULT_MESH_SIZE, LineMesh, beam_load, beam_stiffness, element_triplets, hermite,
                       interpolate, mesh_lines, node_index)

__all__ = ["TensionedBeam", "InitialConfiguration", "initial_configuration", "StitchWires", "stitch_wires",
           "dropper_length_errors", "length_error_response"]

_BAR = np.array([[1.0, -1.0], [-1.0, 1.0]])  # a bar between two dofs, per unit stiffness


def _complement(n: int, fixed: np.ndarray) -> np.ndarray:
    """The indices in range(n) not in ``fixed``, increasing."""
    free = np.ones(n, dtype=bool)
    free[fixed] = False
    return np.flatnonzero(free)


@dataclass
class TensionedBeam:
    """A tensioned beam on given node positions: assembly (COO then CSR) and a solve with
    prescribed nodal displacements (condensed out). With ``joined`` the nodes carry several
    beams one after another (no element where ``joined`` is False): one block-diagonal system."""

    x: np.ndarray  # node positions [m], increasing (within each beam)
    EI: float
    T: float
    q: float  # uniform load [N/m] (> 0 upward)
    joined: np.ndarray | None = None  # (n - 1,): nodes i and i + 1 are the ends of an element

    def assemble(self):
        """(K, f) of the beam; assembled once (the instance is immutable) and reused."""
        cached = self.__dict__.get("_assembled")
        if cached is not None:
            return cached[0], cached[1].copy()
        x = np.asarray(self.x, dtype=float)
        n = x.size
        e = np.arange(n - 1) if self.joined is None else np.flatnonzero(self.joined)
        l = x[e + 1] - x[e]
        dofs = 2 * e[:, None] + np.arange(4)  # (w, w') at both ends of every element
        rows, cols, vals = element_triplets(dofs, beam_stiffness(l, self.EI, self.T))
        K = sp.coo_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n)).tocsr()
        f = np.bincount(dofs.ravel(), weights=beam_load(l, self.q).ravel(), minlength=2 * n)
        self._assembled = (K, f.copy())
        return K, f

    def _condensed(self, fixed: np.ndarray):
        """(free dofs, factor of K_free,free, K_free,fixed, K_fixed,:) for these fixed dofs: the
        last set is kept, so repeated solves with the same supports factorise once. K_free,free
        is positive definite (tension, some w fixed) and a band (dofs node after node)."""
        key = fixed.tobytes()
        cached = self.__dict__.get("_condensed_for")
        if cached is None or cached[0] != key:
            K, _ = self.assemble()
            free = _complement(K.shape[0], fixed)
            Kf = K[free]
            cached = (key, free, BandedCholesky(Kf[:, free]), Kf[:, fixed].tocsr(), K[fixed])
            self._condensed_for = cached
        return cached[1:]

    def solve(self, fixed_nodes, fixed_values, point_loads=None, springs=None):
        """Displacements w at the nodes and reactions at the fixed nodes [N] (> 0: the support
        pushes the beam up). ``point_loads``: {node: force [N] (> 0 up)} or (nodes, forces)
        arrays (forces at one node add up); ``springs``: {node: (stiffness [N/m], rest height [m])}."""
        K, f = self.assemble()
        if point_loads is not None:
            nodes, F = ((list(point_loads), list(point_loads.values())) if isinstance(point_loads, dict)
                        else point_loads)
            f += np.bincount(2 * np.asarray(nodes, dtype=np.int64), weights=np.asarray(F, dtype=float),
                             minlength=f.size)
        fixed = np.asarray(fixed_nodes, dtype=np.int64) * 2
        u = np.zeros(K.shape[0])
        u[fixed] = fixed_values
        if springs:
            ks = np.zeros(K.shape[0])
            for node, (k, z_rest) in springs.items():
                ks[2 * node] += k
                f[2 * node] += k * z_rest
            K = K + sp.diags(ks)
            free = _complement(K.shape[0], fixed)
            u[free] = spla.spsolve(K[free][:, free].tocsc(), f[free] - K[free][:, fixed] @ u[fixed])
            return u[0::2], u[1::2], K[fixed] @ u - f[fixed]
        free, lu, K_free_fixed, K_fixed = self._condensed(fixed)
        u[free] = lu.solve(f[free] - K_free_fixed @ u[fixed])
        return u[0::2], u[1::2], K_fixed @ u - f[fixed]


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
    dropper_length_error: np.ndarray = field(default_factory=lambda: np.zeros(0))  # installation error of
    # each dropper's length [m] (> 0: longer than designed; zeros: as designed)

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


@dataclass(frozen=True)
class StitchWires:
    """The line's stitch wires, one at every support that has droppers within half its length,
    meshed together wire after wire along the line (they do not overlap)."""

    support_x: np.ndarray  # (n_wires,) the support each hangs from [m]
    ends: np.ndarray  # (n_wires, 2) its ends, clipped to the line [m]
    carried: np.ndarray  # (n_droppers,) whether a stitch wire carries the dropper
    mesh: LineMesh  # all of them, one line per wire
    support_node: np.ndarray  # (n_wires,) node at the support
    end_node: np.ndarray  # (n_wires, 2) nodes at the ends
    dropper_node: np.ndarray  # (n_droppers,) node of each carried dropper (-1: none)

    def interior_ends(self, line_end: float) -> np.ndarray:
        """(n_wires, 2) whether each end lies inside the line (on the messenger): the others
        are at the first or last support."""
        return (self.ends > 0.0) & (self.ends < line_end)


def stitch_wires(design: CatenaryDesign, supports: np.ndarray, dpos: np.ndarray,
                 mesh_size: float) -> StitchWires | None:
    """The stitch wires of the design (None without) on the mesh of element length <= mesh_size
    [m]: a dropper is carried by the stitch wire of a support closer than half its length."""
    st = design.stitch_wire
    if st is None:
        return None
    half = st.length / 2
    near = np.clip(np.searchsorted(supports, dpos), 1, supports.size - 1)  # the nearest support
    near = np.where(dpos - supports[near - 1] <= supports[near] - dpos, near - 1, near)
    carried = np.abs(dpos - supports[near]) < half
    has = np.zeros(supports.size, dtype=bool)
    has[near[carried]] = True
    wire_of_support = np.cumsum(has) - 1
    s0 = supports[has]
    ends = np.column_stack([np.maximum(0.0, s0 - half), np.minimum(supports[-1], s0 + half)])
    n_w = s0.size
    wire = np.arange(n_w)
    dw = wire_of_support[near[carried]]  # the wire of each carried dropper
    mesh = mesh_lines(np.concatenate([ends[:, 0], s0, ends[:, 1], dpos[carried]]), mesh_size,
                      np.concatenate([wire, wire, wire, dw]))
    nodes = mesh.point_node
    dropper_node = np.full(dpos.size, -1, dtype=np.int64)
    dropper_node[carried] = nodes[3 * n_w:]
    return StitchWires(support_x=s0, ends=ends, carried=carried, mesh=mesh, support_node=nodes[n_w:2 * n_w],
                       end_node=np.column_stack([nodes[:n_w], nodes[2 * n_w:3 * n_w]]),
                       dropper_node=dropper_node)


def dropper_length_errors(design: CatenaryDesign) -> np.ndarray:
    """Each dropper's installation length error [m] (> 0: longer than designed), in the order
    of ``InitialConfiguration.dropper_x`` (span after span): ``dropper_length_sd`` times
    independent standard normal draws of numpy's default generator (PCG64) seeded with
    ``dropper_seed`` (``design.tolerances``). The seed alone fixes them (at another sd they
    scale with it); zeros at sd = 0."""
    t = design.tolerances
    n = design.spans * design.dropper_count
    if t.dropper_length_sd == 0.0:
        return np.zeros(n)
    return t.dropper_length_sd * np.random.default_rng(t.dropper_seed).standard_normal(n)


def length_error_response(wires, fixed, ties, bars, k, e):
    """Linear static response of tensioned wires joined by droppers to the droppers' length
    errors: displacements of every dof [m] and the change of every dropper's tension [N].

    ``wires``: :class:`TensionedBeam` s, their dofs (w, w' node after node) numbered one wire
    after another; ``fixed``: dofs held (zero displacement); ``ties``: (dofs, to), each of
    ``dofs`` moves with the dof in ``to`` (not held, not fixed); ``bars``: (n, 2) the dofs of
    every dropper's lower and upper end, ``k`` (n,) its axial stiffness [N/m], ``e`` (n,) its
    length error [m]. A dropper longer by e is a bar of rest length longer by e: its energy
    k (u_up - u_low - e)^2 / 2 adds k [[1, -1], [-1, 1]] to K and the loads -k e at the lower
    end, +k e at the upper; its tension changes by k (u_up - u_low - e). The wires' own loads
    are balanced by the configuration the response is added to.
    """
    K = sp.block_diag([b.assemble()[0] for b in wires], format="coo")
    n = K.shape[0]
    xd = np.concatenate([np.repeat(np.asarray(b.x, dtype=float), 2) for b in wires])
    tied, to_dof = (np.asarray(a, dtype=np.int64) for a in ties)
    to = np.arange(n)
    to[tied] = to_dof
    bars = np.asarray(bars, dtype=np.int64)
    rb, cb, vb = element_triplets(bars, k[:, None, None] * _BAR)
    rows, cols = to[np.concatenate([K.row, rb])], to[np.concatenate([K.col, cb])]
    A = sp.coo_matrix((np.concatenate([K.data, vb]), (rows, cols)), shape=(n, n)).tocsr()
    f = (np.bincount(to[bars[:, 0]], weights=-k * e, minlength=n)
         + np.bincount(to[bars[:, 1]], weights=k * e, minlength=n))
    free = _complement(n, np.concatenate([np.asarray(fixed, dtype=np.int64), tied]))
    free = free[np.argsort(xd[free], kind="stable")]  # along the line: a narrow band
    u = np.zeros(n)
    u[free] = BandedCholesky(A[free][:, free]).solve(f[free])
    u[tied] = u[to_dof]
    return u, k * (u[bars[:, 1]] - u[bars[:, 0]] - e)


def _checked_errors(design: CatenaryDesign, length_errors, n: int) -> np.ndarray:
    """The design's errors (None) or the given ones, one finite value [m] per dropper."""
    if length_errors is None:
        return dropper_length_errors(design)
    e = np.asarray(length_errors, dtype=float)
    if e.shape != (n,) or not np.all(np.isfinite(e)):
        raise DesignError(f"design '{design.name}': 'length_errors' must be {n} finite lengths [m], one per "
                          f"dropper (got shape {e.shape})")
    return e


def _check_droppers(design: CatenaryDesign, dpos, length, tension, e=None, source: str = "") -> None:
    """Every dropper longer than 0 and in tension, else DesignError naming the first that is
    not; with length errors ``e`` (from ``source``) the message gives the dropper's error."""
    def fail(j: int, what: str, reason: str):
        if e is not None:
            reason = f"its length error of {e[j]:+.4f} m is too large for this line{source}"
        raise DesignError(f"design '{design.name}': dropper at x = {dpos[j]:g} m would {what}: {reason}")
    if np.any(length <= 0):
        j = int(np.argmin(length))
        fail(j, f"have length {length[j]:.3f} m", f"the messenger (tension {design.messenger.T:g} N, system height "
             f"{design.system_height:g} m) lies below the contact wire there: more messenger tension, less weight on "
             "it or a greater system height lifts it")
    if np.any(tension <= 0):
        j = int(np.argmin(tension))
        fail(j, f"go slack (tension {tension[j]:.1f} N)" if e is not None else f"push ({tension[j]:.1f} N)",
             "the design heights cannot be held by droppers")


#: passes of the stitch wires' and the messenger's heights before they are solved for
_MAX_PASSES = 200


def _affine_fixed_point(f, z0: np.ndarray) -> np.ndarray:
    """The z with f(z) = z of an affine map f (f(z) = A z + b), from f at z0 and at z0 plus
    each unit vector, refined twice."""
    b = f(z0)
    A = np.eye(z0.size) - np.column_stack([f(z0 + e) - b for e in np.eye(z0.size)])
    z = z0 + np.linalg.solve(A, b - z0)
    for _ in range(2):  # refined against f itself (A's columns carry the probes' rounding)
        z = z + np.linalg.solve(A, f(z) - z)
    return z


def _unsettled(design: CatenaryDesign, T_stitch: float, T_messenger: float) -> str:
    return (f"design '{design.name}': the stitch wires (tension {T_stitch:g} N) and the messenger (tension "
            f"{T_messenger:g} N) have no one static shape: the heights where the stitch wires hang from the "
            "messenger are not determined (check both tensions and the stitch wires' length)")


def initial_configuration(design: CatenaryDesign, mesh_size: float = DEFAULT_MESH_SIZE,
                          length_errors=None) -> InitialConfiguration:
    """Solve the static initial configuration (see the module docstring) on a mesh of
    element length <= ``mesh_size`` [m]. ``length_errors``: each dropper's installation
    length error [m] (> 0: longer), in the order of ``dropper_x``; None: the design's
    (:func:`dropper_length_errors`, zeros without tolerances)."""
    if design.messenger is None or design.droppers is None:
        raise DesignError(f"design '{design.name}' has no messenger and droppers: its contact wire "
                          "rests on a foundation and needs no initial configuration")
    check_size(design, mesh_size)
    L, n_sp = design.span_length, design.spans
    supports = L * np.arange(n_sp + 1)
    dpos = (supports[:-1, None] + np.asarray(design.droppers.positions)).ravel()
    stitch = design.stitch_wire
    ends = np.zeros(0)
    if stitch is not None:
        ends = np.concatenate([supports - stitch.length / 2, supports + stitch.length / 2])
        ends = ends[(ends > 0) & (ends < supports[-1])]
    mesh = mesh_lines(np.concatenate([supports, dpos, ends]), mesh_size)
    x = mesh.x
    i_sup = mesh.point_node[:supports.size]
    i_drop = mesh.point_node[supports.size:supports.size + dpos.size]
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
    w_c, slope_c, R = beam.solve(np.concatenate([i_sup, i_drop]),
                                 np.concatenate([np.full(supports.size, h), z_design]),
                                 (i_drop, np.full(dpos.size, -clamp_c)))
    support_force = R[: supports.size]
    F_drop = R[supports.size:]  # upward pull of each dropper on the contact wire
    # a dropper's own weight (length taken as the system height: ~1 N of ~100 N), half at each end
    w_dropper = design.droppers.mass_per_length * G * design.system_height
    hang = F_drop + 0.5 * w_dropper + clamp_m  # what each dropper hangs on what carries it [N]
    # 2. stitch wires carry the droppers within them; the messenger the others
    mw = design.messenger
    top = h + design.system_height
    sw = stitch_wires(design, supports, dpos, mesh_size)
    carried = np.zeros(dpos.size, dtype=bool) if sw is None else sw.carried
    direct = ~carried
    mb = TensionedBeam(x, mw.EI, mw.T, -mw.mass_per_length * G)
    # The stitch wires hang from the messenger at their ends, so where their ends are depends on
    # the messenger's sag (some 0.3 m over half a stitch wire) and what they load the messenger
    # with on where their ends are (a height difference tilts a 3.5 kN wire): iterated to
    # consistency, from the ends at the support height. All stitch wires are one block-diagonal
    # system, factorised once like the messenger's.
    if sw is not None:
        sb = TensionedBeam(sw.mesh.x, 0.0, stitch.T, -stitch.mass_per_length * G, joined=sw.mesh.joined)
        inner = sw.interior_ends(supports[-1])
        tied = sw.end_node[inner]  # stitch-wire nodes hung from the messenger
        tied_m = node_index(x, sw.ends[inner])  # the messenger's nodes there
        s_fixed = np.unique(np.concatenate([sw.support_node, sw.end_node.ravel()]))
        s_tied = np.searchsorted(s_fixed, tied)
        s_loads = (sw.dropper_node[carried], -hang[carried])
    else:
        tied_m = s_tied = np.zeros(0, dtype=np.int64)
    z_end = np.full(tied_m.size, top)
    m_nodes = np.concatenate([i_drop[direct], tied_m])

    def tie_pass(z_end):
        """The messenger's (and stitch wires') heights with the stitch wires' ends at ``z_end``."""
        m_loads, w_s = -hang[direct], None  # no stitch wires
        if sw is not None:
            s_values = np.full(s_fixed.size, top)
            s_values[s_tied] = z_end
            w_s, _, R_s = sb.solve(s_fixed, s_values, s_loads)
            m_loads = np.concatenate([m_loads, -R_s[s_tied]])
        w_m, _, _ = mb.solve(i_sup, np.full(supports.size, top), (m_nodes, m_loads))
        return w_m, w_s

    # Passes from the ends at the support height settle a usual design in some ten; where they
    # would not (stitch wires pulling harder than the messenger holds: each pass moves the
    # ends further), the heights are the fixed point of the affine map one pass is, solved.
    changes = []
    while True:
        w_m, w_s = tie_pass(z_end)
        new = w_m[tied_m]
        changes.append(float(np.max(np.abs(new - z_end), initial=0.0)))
        z_end = new
        if changes[-1] < 1e-11:
            break
        if len(changes) == _MAX_PASSES or (len(changes) > 8 and not changes[-1] < 0.5 * changes[-9]):
            # slower than halving in 8 passes: solved, from the support height
            z_end = _affine_fixed_point(lambda z: tie_pass(z)[0][tied_m], np.full(tied_m.size, top))
            w_m, w_s = tie_pass(z_end)
            if not np.max(np.abs(w_m[tied_m] - z_end), initial=0.0) < 1e-9:
                raise DesignError(_unsettled(design, stitch.T, mw.T))
            break

    def carrier_height(w_m, w_s):
        z = np.empty(dpos.size)
        z[direct] = w_m[i_drop[direct]]
        if sw is not None:
            z[carried] = w_s[sw.dropper_node[carried]]
        return z

    length = carrier_height(w_m, w_s) - z_design
    tension = F_drop + 0.5 * w_dropper
    _check_droppers(design, dpos, length, tension)
    e = _checked_errors(design, length_errors, dpos.size)
    if np.any(e != 0.0):
        # 4. the droppers cut to these lengths plus the errors (as bars of that rest length; an
        #    explicit stiffness is the bar's own): the wires joined by them respond
        dr = design.droppers
        k = np.full(dpos.size, dr.stiffness) if dr.stiffness else dr.EA / (length + e)
        stitch_part = None if sw is None else (sb, sw, np.setdiff1d(s_fixed, tied), tied, tied_m)
        u_c, u_m, u_s, dT = _joined_response(beam, mb, stitch_part, i_sup, i_drop, carried, k, e)
        support_force = support_force + beam.assemble()[0][2 * i_sup] @ u_c
        w_c, slope_c, w_m = w_c + u_c[0::2], slope_c + u_c[1::2], w_m + u_m[0::2]
        if sw is not None:
            w_s = w_s + u_s[0::2]
        length = carrier_height(w_m, w_s) - w_c[i_drop]
        tension = tension + dT
        t = design.tolerances
        source = (f" ('dropper_length_sd' = {t.dropper_length_sd:g} m, 'dropper_seed' = {t.dropper_seed})"
                  if length_errors is None else " (the 'length_errors' given)")
        _check_droppers(design, dpos, length, tension, e, source)
    stitch_xz = ()
    if sw is not None:
        cuts = np.flatnonzero(~sw.mesh.joined) + 1
        stitch_xz = tuple(zip(np.split(sw.mesh.x, cuts), np.split(w_s, cuts)))
    return InitialConfiguration(x=x, z_contact=w_c, slope_contact=slope_c, z_messenger=w_m, dropper_x=dpos,
                                dropper_length=length, dropper_tension=tension, support_force=support_force,
                                support_x=supports, span_length=L, span_index=n_sp // 2,
                                stitch_shapes=stitch_xz, dropper_length_error=e)


def _joined_response(contact: TensionedBeam, messenger: TensionedBeam, stitch, i_sup, i_drop, carried, k, e):
    """:func:`length_error_response` of the contact wire, the messenger and the stitch wires
    (``stitch``: None, or (their beam, StitchWires, the nodes held, the nodes tied to the
    messenger, the messenger's nodes there)), held at the supports as in the statics: the
    displacements (w, w' per node) of each wire (None for no stitch wires) and each dropper's
    change of tension."""
    n_c = 2 * contact.x.size
    wires, fixed = [contact, messenger], [2 * i_sup, n_c + 2 * i_sup]
    upper = n_c + 2 * np.asarray(i_drop)
    ties = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
    if stitch is not None:
        sb, sw, held, tied, tied_m = stitch
        wires.append(sb)
        fixed.append(2 * n_c + 2 * held)
        ties = (2 * n_c + 2 * tied, n_c + 2 * tied_m)
        upper[carried] = 2 * n_c + 2 * sw.dropper_node[carried]
    u, dT = length_error_response(wires, np.concatenate(fixed), ties, np.column_stack([2 * i_drop, upper]), k, e)
    return u[:n_c], u[n_c:2 * n_c], (u[2 * n_c:] if stitch is not None else None), dT
