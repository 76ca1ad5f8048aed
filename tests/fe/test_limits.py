"""Size limits of the FE catenary, and its vectorised mesh, statics and assembly against
straightforward element-by-element references written here."""
import time
import tomllib
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp

from catenary_model.fe import assemble, initial_configuration, load_design
from catenary_model.fe.design import (DESIGN_DIR, MAX_DOFS, MAX_SPANS, DesignError, check_size,
                                      design_from_dict, estimated_dofs)
from catenary_model.fe.elements import line_mesh, mesh_lines
from catenary_model.fe.statics import TensionedBeam, stitch_wires
from pcosim_base import ParameterError


def _seed_dict(**changes):
    d = tomllib.loads((DESIGN_DIR / "seed.toml").read_text())
    d.update(changes)
    return d


# -- the limits -------------------------------------------------------------------------------

@pytest.mark.parametrize("spans", [MAX_SPANS + 1, 10_000, 10**12])
def test_too_many_spans_are_refused_at_once(spans):
    t0 = time.perf_counter()
    with pytest.raises(DesignError) as exc:
        design_from_dict(_seed_dict(spans=spans), "seed.toml")
    assert time.perf_counter() - t0 < 1.0
    assert str(exc.value) == f"seed.toml: 'spans' must be an integer in [1, {MAX_SPANS}] (got {spans})"
    assert isinstance(exc.value, ParameterError) and "\n" not in str(exc.value)


def test_too_many_spans_are_refused_before_meshing_also_without_the_file():
    """A design made in code (not read from TOML) is checked where the FE model starts."""
    d = replace(load_design("seed"), spans=10_000)
    for build in (assemble, initial_configuration):
        t0 = time.perf_counter()
        with pytest.raises(DesignError, match=rf"'spans' must be in \[1, {MAX_SPANS}\] \(got 10000\)"):
            build(d, 0.5)
        assert time.perf_counter() - t0 < 1.0


def test_too_many_dofs_are_refused_before_meshing_with_the_spans_that_fit():
    d = replace(load_design("seed"), spans=MAX_SPANS)
    n = estimated_dofs(d, 0.05)
    assert n > MAX_DOFS
    t0 = time.perf_counter()
    for build in (assemble, initial_configuration):
        with pytest.raises(DesignError) as exc:
            build(d, 0.05)
    assert time.perf_counter() - t0 < 1.0
    msg = str(exc.value)
    assert msg.startswith(f"design 'seed': 'spans' = {MAX_SPANS} (of 65 m) at mesh_size 0.05 m makes about "
                          f"{n:.3g} dofs, more than the {MAX_DOFS:.3g} the FE model takes")
    fit = int(msg.split("'spans' must be in [1, ")[1].split("]")[0])
    assert estimated_dofs(replace(d, spans=fit), 0.05) <= MAX_DOFS < estimated_dofs(replace(d, spans=fit + 1), 0.05)
    assert "\n" not in msg


def test_a_huge_span_is_refused_without_meshing_it():
    d = replace(load_design("uniform_string"), spans=1, span_length=1e12)
    t0 = time.perf_counter()
    with pytest.raises(DesignError, match="'span_length' must be shorter"):
        assemble(d, 0.01)
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("name", ["seed", "en50318_2002", "uniform_string"])
@pytest.mark.parametrize("mesh", [0.1, 0.5, 2.0])
def test_the_dof_estimate_bounds_the_model_closely(name, mesh):
    d = replace(load_design(name), spans=4)
    n = assemble(d, mesh).n_dof
    assert n <= estimated_dofs(d, mesh) <= 1.05 * n + 10
    assert check_size(d, mesh) == estimated_dofs(d, mesh)


@pytest.mark.slow
def test_a_line_of_the_most_spans_assembles():
    """MAX_SPANS spans of the seed line at the default mesh: built, and the same k_z in span 15
    as the 30-span line's (the line's length does not matter far from its ends)."""
    from catenary_model.fe import vertical_stiffness
    t0 = time.perf_counter()
    m = assemble(replace(load_design("seed"), spans=MAX_SPANS))
    assert time.perf_counter() - t0 < 120
    assert m.n_dof <= MAX_DOFS and m.dropper_dofs.shape[0] == 7 * MAX_SPANS
    x = 15 * 65.0 + np.array([0.0, 6.0, 32.5])  # a support, a dropper, mid-span
    kz = vertical_stiffness(assemble(load_design("seed")), x)
    assert vertical_stiffness(m, x) == pytest.approx(kz, rel=1e-6)


@pytest.mark.slow
def test_a_line_near_the_most_dofs_assembles():
    d = replace(load_design("seed"), spans=MAX_SPANS)
    mesh = next(h for h in np.arange(0.05, 1.0, 0.01) if estimated_dofs(d, h) <= MAX_DOFS)
    t0 = time.perf_counter()
    m = assemble(d, mesh)
    assert time.perf_counter() - t0 < 300
    assert 0.9 * MAX_DOFS < m.n_dof <= MAX_DOFS


# -- references, element by element ----------------------------------------------------------

def _ref_line_mesh(points, h):
    pts = np.unique(np.round(points, 9))
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        k = max(1, int(np.ceil((b - a) / h - 1e-9)))
        out.append(a + (b - a) * np.arange(1, k + 1) / k)
    return np.concatenate(out)


def _ref_stiffness(l, EI, T):
    kb = EI / l**3 * np.array([[12, 6 * l, -12, 6 * l], [6 * l, 4 * l**2, -6 * l, 2 * l**2],
                               [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l**2, -6 * l, 4 * l**2]])
    kg = T / (30 * l) * np.array([[36, 3 * l, -36, 3 * l], [3 * l, 4 * l**2, -3 * l, -l**2],
                                  [-36, -3 * l, 36, -3 * l], [3 * l, -l**2, -3 * l, 4 * l**2]])
    return kb + kg


def _ref_mass(l, m):
    return m * l / 420 * np.array([[156, 22 * l, 54, -13 * l], [22 * l, 4 * l**2, 13 * l, -3 * l**2],
                                   [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l**2, -22 * l, 4 * l**2]])


class _RefBuilder:
    def __init__(self):
        self.n, self.triplets, self.fixed, self.x_of = 0, [], set(), []

    def new(self, k, x):
        self.x_of.append(np.asarray(x, dtype=float))
        self.n += k
        return np.arange(self.n - k, self.n)

    def add(self, dofs, k=None, m=None):
        nd = len(dofs)
        k = np.zeros((nd, nd)) if k is None else np.asarray(k, dtype=float)
        m = np.zeros((nd, nd)) if m is None else np.asarray(m, dtype=float)
        for i in range(nd):
            for j in range(nd):
                self.triplets.append((dofs[i], dofs[j], k[i, j], m[i, j]))

    def wire(self, x, EI, T, mpl, w, r, linear=False):
        if linear:
            self.fixed.update(int(v) for v in r)
            for e in range(x.size - 1):
                l = x[e + 1] - x[e]
                self.add([w[e], w[e + 1]], T / l * np.array([[1, -1], [-1, 1]]),
                         mpl * l / 12 * np.array([[5, 1], [1, 5]]))
            return None
        pairs = []
        for e in range(x.size - 1):
            if EI == 0.0:
                pairs.append(self.new(2, [x[e], x[e + 1]]))
            else:
                pairs.append([r[e], r[e + 1]])
            l = x[e + 1] - x[e]
            self.add([w[e], pairs[e][0], w[e + 1], pairs[e][1]], _ref_stiffness(l, EI, T), _ref_mass(l, mpl))
        if EI == 0.0:
            self.fixed.update(int(v) for v in r)
        return np.array(pairs)

    def matrices(self):
        r, c, kv, mv = (np.array(v) for v in zip(*self.triplets))
        K = sp.coo_matrix((kv, (r, c)), shape=(self.n, self.n)).tocsr()
        M = sp.coo_matrix((mv, (r, c)), shape=(self.n, self.n)).tocsr()
        keep = np.array([i for i in range(self.n) if i not in self.fixed])
        xd = np.concatenate(self.x_of)
        keep = keep[np.argsort(xd[keep], kind="stable")]
        index = -np.ones(self.n, dtype=int)
        index[keep] = np.arange(keep.size)
        return K[keep][:, keep], M[keep][:, keep], index, xd[keep]


def _ref_assemble(d, h, conf):
    """The model element by element, node by dict, about the configuration ``conf``."""
    key = lambda v: round(float(v), 9)  # noqa: E731
    b = _RefBuilder()
    sup, dpos, xc = conf.support_x, conf.dropper_x, conf.x
    if d.messenger is None:
        wc, rc = b.new(xc.size, xc), b.new(xc.size, xc)
        rot = b.wire(xc, d.contact_wire.EI, d.contact_wire.T, d.contact_wire.mass_per_length, wc, rc)
        for e in range(xc.size - 1):
            b.add([wc[e], rot[e, 0], wc[e + 1], rot[e, 1]], _ref_mass(xc[e + 1] - xc[e], d.foundation.stiffness))
        b.fixed.update({int(wc[0]), int(wc[-1])})
        K, M, index, dof_x = b.matrices()
        return K, M, index[wc], index[rot], np.zeros((0, 2), dtype=int), dof_x
    wc, rc = b.new(xc.size, xc), b.new(xc.size, xc)
    rot = b.wire(xc, d.contact_wire.EI, d.contact_wire.T, d.contact_wire.mass_per_length, wc, rc)
    nc = {key(v): i for i, v in enumerate(xc)}
    b.fixed.update({int(wc[0]), int(wc[-1])})
    for s0 in sup[1:-1]:
        b.add([wc[nc[key(s0)]]], [[d.steady_arm.stiffness]], [[d.steady_arm.mass]])
    st = d.stitch_wire
    carried = np.zeros(dpos.size, dtype=bool)
    wires, ends = [], []
    if st is not None:
        for s0 in sup:
            near = np.flatnonzero(np.abs(dpos - s0) < st.length / 2)
            carried[near] = True
            ends += [s0 - st.length / 2, s0 + st.length / 2]
            if near.size:
                wires.append((s0, near, max(0.0, s0 - st.length / 2), min(sup[-1], s0 + st.length / 2)))
    ends = [e for e in ends if 0 < e < sup[-1]]
    xm = _ref_line_mesh(np.concatenate([sup, dpos[~carried], ends]), h)
    wm, rm = b.new(xm.size, xm), b.new(xm.size, xm)
    b.wire(xm, d.messenger.EI, d.messenger.T, d.messenger.mass_per_length, wm, rm)
    nm = {key(v): i for i, v in enumerate(xm)}
    k_sup = d.messenger_support_stiffness
    b.fixed.update({int(wm[nm[key(sup[0])]]), int(wm[nm[key(sup[-1])]])})
    for s0 in sup[1:-1]:
        if np.isinf(k_sup):
            b.fixed.add(int(wm[nm[key(s0)]]))
        else:
            b.add([wm[nm[key(s0)]]], [[k_sup]])
    carrier = {j: wm[nm[key(dpos[j])]] for j in np.flatnonzero(~carried)}
    for s0, near, a, e in wires:
        xs = _ref_line_mesh(np.concatenate([[a, s0, e], dpos[near]]), h)
        ws, rs = b.new(xs.size, xs), b.new(xs.size, xs)
        ns = {key(v): i for i, v in enumerate(xs)}
        for v in (a, e, s0):
            b.fixed.add(int(ws[ns[key(v)]]))
        for v in (a, e):
            if 0 < v < sup[-1]:
                ws[ns[key(v)]] = wm[nm[key(v)]]
        if not np.isinf(k_sup) and 0 < s0 < sup[-1]:
            ws[ns[key(s0)]] = wm[nm[key(s0)]]
        b.wire(xs, 0.0, st.T, st.mass_per_length, ws, rs, linear=True)
        for j in near:
            carrier[j] = ws[ns[key(dpos[j])]]
    dr = d.droppers
    dd = []
    for j, x in enumerate(dpos):
        k = dr.stiffness if dr.stiffness else dr.EA / conf.dropper_length[j]
        m_half = 0.5 * dr.mass_per_length * conf.dropper_length[j]
        dd.append((wc[nc[key(x)]], carrier[j]))
        b.add(dd[-1], k * np.array([[1, -1], [-1, 1]]),
              np.diag([m_half + dr.clamp_mass_contact, m_half + dr.clamp_mass_messenger]))
    K, M, index, dof_x = b.matrices()
    return K, M, index[wc], index[rot], index[np.array(dd)], dof_x


def _designs():
    seed = replace(load_design("seed"), spans=3)
    cw = seed.contact_wire
    return {"seed": seed,
            "seed_rigid_supports": replace(seed, messenger_support_stiffness=np.inf),
            "seed_no_stitch_wires": replace(seed, stitch_wire=None),
            "seed_string_contact_wire": replace(seed, contact_wire=replace(cw, EI=0.0)),
            "seed_one_span": replace(seed, spans=1),
            "en50318_2002": replace(load_design("en50318_2002"), spans=3),
            "uniform_string": replace(load_design("uniform_string"), spans=3)}


@pytest.mark.parametrize("name", list(_designs()))
@pytest.mark.parametrize("mesh", [0.5, 1.3])
def test_assembly_is_the_element_by_element_one(name, mesh):
    """K, M and every dof map as the reference builds them, to 1e-12 of the largest entry."""
    d = _designs()[name]
    m = assemble(d, mesh)
    K, M, c_dof, r_dof, d_dofs, dof_x = _ref_assemble(d, mesh, m.config)
    for new, ref in ((m.K, K), (m.M, M)):
        assert new.shape == ref.shape
        assert abs(new - ref).max() <= 1e-12 * abs(ref).max()
    assert np.array_equal(m.contact_dof, c_dof) and np.array_equal(m.contact_rot_dof, r_dof)
    assert np.array_equal(m.dropper_dofs, d_dofs) and np.array_equal(m.dof_x, dof_x)


def test_mesh_is_the_interval_by_interval_one():
    rng = np.random.default_rng(3)
    for _ in range(50):
        pts = np.concatenate([rng.uniform(0, 200, rng.integers(1, 40)), [0.0, 200.0, 100.0, 100.0 + 1e-12]])
        h = rng.uniform(0.05, 7.0)
        assert np.array_equal(line_mesh(pts, h), _ref_line_mesh(pts, h))
        other = rng.uniform(300, 400, 5)
        two = mesh_lines(np.concatenate([other, pts]), h, np.r_[np.ones(5, int), np.zeros(pts.size, int)])
        assert np.array_equal(two.x, np.concatenate([_ref_line_mesh(pts, h), _ref_line_mesh(other, h)]))
        n0 = _ref_line_mesh(pts, h).size
        assert np.allclose(two.x[two.point_node], np.round(np.concatenate([other, pts]), 9), rtol=0, atol=1e-9)
        assert np.all(two.point_node[:5] >= n0) and np.all(two.point_node[5:] < n0)
        assert np.array_equal(two.line, np.r_[np.zeros(n0, int), np.ones(two.x.size - n0, int)])
        assert np.array_equal(two.joined, np.arange(1, two.x.size) != n0)


@pytest.mark.parametrize("EI", [0.0, 238.7])
def test_beam_system_is_the_element_by_element_one(EI):
    x = _ref_line_mesh(np.array([0.0, 3.0, 7.5, 20.0]), 0.7)
    q = -12.0
    K, f = TensionedBeam(x, EI, 15_000.0, q).assemble()
    Kr, fr = np.zeros((2 * x.size,) * 2), np.zeros(2 * x.size)
    for e in range(x.size - 1):
        l = x[e + 1] - x[e]
        s = slice(2 * e, 2 * e + 4)
        Kr[s, s] += _ref_stiffness(l, EI, 15_000.0)
        fr[s] += q * l * np.array([0.5, l / 12, 0.5, -l / 12])
    assert np.abs(K.toarray() - Kr).max() <= 1e-12 * np.abs(Kr).max()
    assert np.abs(f - fr).max() <= 1e-12 * np.abs(fr).max()
    # two beams on one numbering: the block-diagonal of the two
    y = x[-1] + 5.0 + x
    both = TensionedBeam(np.concatenate([x, y]), EI, 15_000.0, q, joined=np.r_[np.ones(x.size - 1, bool), False,
                                                                               np.ones(x.size - 1, bool)])
    K2, f2 = both.assemble()
    assert np.abs(K2.toarray() - np.kron(np.eye(2), Kr)).max() <= 1e-12 * np.abs(Kr).max()
    assert np.abs(f2 - np.tile(fr, 2)).max() <= 1e-12 * np.abs(fr).max()


def test_stitch_wires_are_the_support_by_support_ones():
    d = replace(load_design("seed"), spans=4)
    conf = initial_configuration(d)
    sup, dpos, half = conf.support_x, conf.dropper_x, d.stitch_wire.length / 2
    sw = stitch_wires(d, sup, dpos, 0.5)
    cuts = np.flatnonzero(~sw.mesh.joined) + 1
    meshes = np.split(sw.mesh.x, cuts)
    assert len(meshes) == sup.size
    for i, s0 in enumerate(sup):
        near = np.flatnonzero(np.abs(dpos - s0) < half)
        a, e = max(0.0, s0 - half), min(sup[-1], s0 + half)
        assert sw.support_x[i] == s0 and tuple(sw.ends[i]) == (a, e)
        assert np.array_equal(meshes[i], _ref_line_mesh(np.concatenate([[a, s0, e], dpos[near]]), 0.5))
        assert np.all(sw.carried[near]) and np.allclose(sw.mesh.x[sw.dropper_node[near]], dpos[near], atol=1e-9)
        assert sw.mesh.x[sw.support_node[i]] == pytest.approx(s0, abs=1e-9)
    assert np.count_nonzero(sw.carried) == sum(np.count_nonzero(np.abs(dpos - s) < half) for s in sup)
    assert len(conf.stitch_shapes) == sup.size
