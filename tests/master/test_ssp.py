"""Scenarios as SSP 1.0 archives: written by `pcosim export`, valid against the SSP 1.0
schemas (those fmpy ships), read back by `pcosim run`, and bad archives refused in one line."""
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from orchestrator.build import resolve_fmus
from orchestrator.run import run_scenario
from orchestrator.scenario import ScenarioError, load_scenario
from orchestrator.ssp import export_ssp, load_ssp
from orchestrator.shipped import SCENARIO_DIR

SCENARIOS = SCENARIO_DIR


def _schema(name):
    import fmpy
    from lxml import etree

    return etree.XMLSchema(etree.parse(os.path.join(os.path.dirname(fmpy.__file__), "ssp", "schema", name)))


@pytest.mark.parametrize("name", ["asm2_single", "asm2_double"])
def test_export_is_valid_ssp_1_0_and_runs_as_the_scenario_does(tmp_path, fmu_dir, name):
    """The archive's SystemStructure.ssd and every .ssv validate against the SSP 1.0 XML
    schemas; run from the archive, the system gives the scenario's results to the bit."""
    from lxml import etree

    sc = load_scenario(SCENARIOS / f"{name}.toml").with_run(stop_time=2.0, error_estimate=False)
    ssp = export_ssp(sc, tmp_path / f"{name}.ssp", paths=resolve_fmus(sc, fmu_dir))
    ssd, ssv = _schema("SystemStructureDescription.xsd"), _schema("SystemStructureParameterValues.xsd")
    with zipfile.ZipFile(ssp) as z:
        names = z.namelist()
        assert ssd.validate(etree.fromstring(z.read("SystemStructure.ssd"))), ssd.error_log
        for n in names:
            if n.endswith(".ssv"):
                assert ssv.validate(etree.fromstring(z.read(n))), (n, ssv.error_log)
    assert sum(n.endswith(".fmu") for n in names) == len(sc.instances)
    back = load_ssp(ssp, tmp_path / "unpacked")
    assert [i.parameters for i in back.instances] == [i.parameters for i in sc.instances]
    assert back.connections == sc.connections and back.run == sc.run and back.pantographs == sc.pantographs
    a = run_scenario(sc, build_dir=fmu_dir, progress=False, write_plots=False)
    b = run_scenario(back, progress=False, write_plots=False)
    for role in sc.pantographs:
        assert np.array_equal(a.data[role.force], b.data[role.force])


def test_transformations_go_into_the_archive_as_linear_transformations(tmp_path, fmu_dir):
    text = (SCENARIOS / "asm2_single.toml").read_text().replace(
        '["pantograph.F_contact", "catenary.F_contact_1"]',
        '{ source = "pantograph.F_contact", target = "catenary.F_contact_1", factor = 1.0, offset = 0.5 }')
    p = tmp_path / "s.toml"
    p.write_text(text)
    sc = load_scenario(p)
    back = load_ssp(export_ssp(sc, tmp_path / "s.ssp", paths=resolve_fmus(sc, fmu_dir)), tmp_path / "u")
    assert back.connections[0].offset == 0.5 and back.connections[0].factor == 1.0


def _bad_archives(tmp_path, good):
    not_zip = tmp_path / "not_zip.ssp"
    not_zip.write_text("hello")
    no_ssd = tmp_path / "no_ssd.ssp"
    with zipfile.ZipFile(no_ssd, "w") as z:
        z.writestr("readme.txt", "x")
    with zipfile.ZipFile(good) as z:
        ssd = z.read("SystemStructure.ssd").decode()
        files = {n: z.read(n) for n in z.namelist()}
    def variant(name, text, drop=None):
        p = tmp_path / name
        with zipfile.ZipFile(p, "w") as z:
            for n, data in files.items():
                if n != drop and n != "SystemStructure.ssd":
                    z.writestr(n, data)
            z.writestr("SystemStructure.ssd", text)
        return p
    fmu = next(n for n in files if n.endswith(".fmu"))
    return [
        (not_zip, "SSP archive 'not_zip.ssp' is not a zip archive"),
        (no_ssd, "SSP archive 'no_ssd.ssp' has no SystemStructure.ssd"),
        (variant("no_fmu.ssp", ssd, drop=fmu), f"names the FMU '{fmu}', which the archive does not contain"),
        (variant("bad_conn.ssp", ssd.replace('endConnector="F_contact_1"', 'endConnector="F_contact_9"')),
         "names the connector 'catenary.F_contact_9', which 'catenary' does not declare"),
    ]


def test_bad_archives_get_one_line_naming_the_file_and_exit_2(tmp_path, fmu_dir):
    sc = load_scenario(SCENARIOS / "asm2_single.toml")
    good = export_ssp(sc, tmp_path / "good.ssp", paths=resolve_fmus(sc, fmu_dir))
    for path, message in _bad_archives(tmp_path, good):
        with pytest.raises(ScenarioError) as exc:
            load_ssp(path, tmp_path / "u")
        assert message in str(exc.value)
        done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(path), "--out",
                               str(tmp_path / "o"), "--no-progress"], capture_output=True, text=True)
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and message in done.stderr, done.stderr


def test_an_archive_without_our_annotation_runs_with_the_command_line_options(tmp_path, fmu_dir):
    """An archive as another tool writes it (no pcosim annotation): the default experiment's
    stop time, the options of `pcosim run` for the rest."""
    import json
    import re

    sc = load_scenario(SCENARIOS / "asm2_single.toml").with_run(stop_time=1.0)
    ours = export_ssp(sc, tmp_path / "ours.ssp", paths=resolve_fmus(sc, fmu_dir))
    foreign = tmp_path / "foreign.ssp"
    with zipfile.ZipFile(ours) as zin, zipfile.ZipFile(foreign, "w") as zout:
        for n in zin.namelist():
            data = zin.read(n)
            if n == "SystemStructure.ssd":
                data = re.sub(rb"\s*<ssd:Annotations>.*</ssd:Annotations>", b"", data, flags=re.S)
                assert b"org.pcosim.scenario" not in data
            zout.writestr(n, data)
    back = load_ssp(foreign, tmp_path / "u")
    assert back.run.stop_time == 1.0 and back.run.algorithm == "jacobi" and not back.pantographs
    done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(foreign), "--out", str(tmp_path / "o"),
                           "--step", "0.002", "--algorithm", "gauss-seidel", "--no-progress"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["steps"] == 500 and s["settings"]["algorithm"] == "gauss-seidel"
    assert np.load(tmp_path / "o" / "results.npz")["pantograph.F_contact"].size == 501
