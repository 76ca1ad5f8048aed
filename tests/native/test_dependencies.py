"""Every FMU's declared output dependencies (ModelStructure/Outputs) against the real FMU:
from a state reached by stepping, each input is set to another value without a step and
every output read again. An output that changes must be declared dependent on that input;
one declared dependent must change for some of the changes tried. Changes: a small one
(the linear response, 1e-6 of the input's scale) and two large ones of either sign (contact
lost or pressed harder, the regime switched), for the pythonfmu and the native FMUs."""
import numpy as np
import pytest
from fmpy import read_model_description

from orchestrator.fmi import FmuInstance
from tests.helpers import REPO_ROOT

H = 1e-3


def _start_and_scale(name: str) -> tuple[float, float]:
    """An input's start value and the scale of its changes: a wire height or a contact force."""
    return (5.3, 0.1) if name == "z_wire" else (150.0 - int(name.rsplit("_", 1)[1]), 100.0)


def declared(path) -> dict[str, set[str]]:
    """{output: the inputs it is declared to depend on}."""
    md = read_model_description(str(path))
    return {u.variable.name: {d.name for d in (u.dependencies or [])} for u in md.outputs}


def observed(path, parameters: dict) -> dict[str, set[str]]:
    """{output: the inputs whose change, without a step, changes it} of the real FMU."""
    inst = FmuInstance("dep", path)
    inputs = [v.name for v in inst.md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in inst.md.modelVariables if v.causality == "output"]
    inst.enter_initialization(0.0)
    inst.set_parameters(parameters)
    _, set_in = inst.real_accessor(inputs)
    get_out, _ = inst.real_accessor(outputs)
    u0 = [_start_and_scale(n)[0] for n in inputs]
    set_in(u0)
    inst.exit_initialization()
    t = 0.0
    for k in range(30):
        set_in([u * (1 + 1e-3 * np.sin(0.4 * k)) for u in u0])
        inst.do_step(t, H)
        t += H
    s = inst.get_state()
    y0 = np.array(get_out())
    out = {o: set() for o in outputs}
    for j, name in enumerate(inputs):
        scale = _start_and_scale(name)[1]
        for du in (1e-6 * scale, scale, -scale):
            inst.set_state(s)
            u = list(inst.real_accessor(inputs)[0]())
            u[j] += du
            set_in(u)
            y = np.array(get_out())
            for o in np.flatnonzero(y != y0):
                out[outputs[o]].add(name)
    inst.free_state(s)
    inst.close()
    return out


def _check(path, parameters):
    d, o = declared(path), observed(path, parameters)
    assert set(d) == set(o)
    undeclared = {k: sorted(o[k] - d[k]) for k in o if o[k] - d[k]}
    idle = {k: sorted(d[k] - o[k]) for k in o if d[k] - o[k]}
    assert not undeclared, f"outputs that change with inputs they are not declared to depend on: {undeclared}"
    assert not idle, f"outputs declared to depend on inputs that do not change them: {idle}"
    return d


@pytest.fixture(scope="module")
def design(tmp_path_factory):
    p = tmp_path_factory.mktemp("designs") / "seed4.toml"
    p.write_text((REPO_ROOT / "catenary_model" / "fe" / "designs" / "seed.toml").read_text()
                 .replace("spans = 30", "spans = 4"))
    return p


@pytest.mark.parametrize("fmu", ["Pantograph3Mass", "Pantograph2Mass"])
def test_pantographs(fmu_dir, native_pantographs, fmu):
    for path in (fmu_dir / f"{fmu}.fmu", native_pantographs[fmu]):
        d = _check(path, {})
        assert d["F_contact"] == {"z_wire"} and d["dF_contact_dz_wire"] == {"z_wire"}


def test_catenary_asm2(fmu_dir, native_single):
    d = _check(fmu_dir / "CatenaryASM2.fmu", {"n_pantographs": 2, "L": 40.0})
    assert all(not v for v in d.values())  # no output feeds through: each is the state at the step's end
    _check(native_single.instance("catenary").fmu, {})


def test_catenary_fe(fmu_dir, design):
    d = _check(fmu_dir / "CatenaryFE.fmu", {"design": str(design), "x_start": 70.0, "F_mean": 150.0,
                                            "n_pantographs": 2, "L": 30.0})
    assert all(not v for v in d.values())
