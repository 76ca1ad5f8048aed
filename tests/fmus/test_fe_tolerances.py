"""The CatenaryFE FMU's dropper length errors (parameters dropper_length_sd, dropper_seed)
through fmpy: they move the initial contact wire as the statics say, reproducibly."""
from dataclasses import replace

import numpy as np
import pytest

from catenary_model.fe import initial_configuration, load_design, with_tolerances
from orchestrator.fmi import FmuError, FmuInstance

X_START = 80.0  # [m], in the second span
OUT = ["z_wire_1", "w_1", "uplift_max", "dropper_force_min"]


def _run(fmu_dir, design, steps=20, **parameters):
    """The outputs at initialisation and after each of ``steps`` steps of 1 ms under F_mean."""
    inst = FmuInstance("fe", fmu_dir / "CatenaryFE.fmu")
    try:
        inst.enter_initialization(0.0)
        inst.set_parameters({"design": str(design), "x_start": X_START, "F_mean": 150.0, **parameters})
        inst.exit_initialization()
        get, _ = inst.real_accessor(OUT)
        _, set_ = inst.real_accessor(["F_contact_1"])
        out = [get()]
        for k in range(steps):
            set_([150.0])
            inst.do_step(k * 1e-3, 1e-3)
            out.append(get())
        return np.array(out)
    finally:
        inst.close()


def test_dropper_errors_move_the_initial_contact_wire(fmu_dir, short_design):
    """sd = 5 mm, seed 3: z_wire_1 at t = 0 moves by millimetres, by the statics' change of z0
    there (the static deflection under F_mean barely changes); the same seed twice gives the
    same outputs bitwise; the defaults (-1: the design's, none) are sd = 0."""
    plain = _run(fmu_dir, short_design)
    zero = _run(fmu_dir, short_design, dropper_length_sd=0.0, dropper_seed=3)
    a = _run(fmu_dir, short_design, dropper_length_sd=0.005, dropper_seed=3)
    b = _run(fmu_dir, short_design, dropper_length_sd=0.005, dropper_seed=3)
    assert np.array_equal(plain, zero)
    assert np.array_equal(a, b)
    d = replace(load_design("seed"), spans=4)
    dz0 = float(initial_configuration(with_tolerances(d, 0.005, 3)).contact_height([X_START])[0]
                - initial_configuration(d).contact_height([X_START])[0])
    change = a[0, 0] - zero[0, 0]
    assert 5e-4 < abs(change) < 0.01
    assert change == pytest.approx(dz0, abs=2e-5)
    assert np.all(np.isfinite(a)) and np.all(a[:, 3] > 0)


def test_the_design_files_tolerances_are_the_default(fmu_dir, short_design, tmp_path):
    """A design file with [tolerances] and the FMU's parameters at -1 (their default) run as
    the plain design with the same values set as FMU parameters."""
    p = tmp_path / "seed4_tol.toml"
    p.write_text(short_design.read_text().replace("dropper_length_sd = 0.0 ", "dropper_length_sd = 0.005 ")
                 .replace("dropper_seed = 0 ", "dropper_seed = 3 "))
    assert load_design(p).tolerances.dropper_length_sd == 0.005
    from_file = _run(fmu_dir, p, steps=5)
    set_here = _run(fmu_dir, short_design, steps=5, dropper_length_sd=0.005, dropper_seed=3)
    assert np.array_equal(from_file, set_here)
    overridden = _run(fmu_dir, p, steps=5, dropper_length_sd=0.0)
    assert np.array_equal(overridden, _run(fmu_dir, short_design, steps=5))


def test_a_bad_tolerance_is_refused(fmu_dir):
    inst = FmuInstance("bad", fmu_dir / "CatenaryFE.fmu")
    inst.enter_initialization(0.0)
    inst.set_parameters({"dropper_length_sd": 0.2})
    with pytest.raises(FmuError, match=r"'dropper_length_sd' must be in \[0, 0.05\] m \(got 0.2\)"):
        inst.exit_initialization()
    inst.close()
