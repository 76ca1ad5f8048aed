"""The FMU build: a digest of every bundled source decides what is rebuilt."""
import shutil

from orchestrator import build


def test_a_change_inside_a_subpackage_rebuilds_the_fmus_that_bundle_it(tmp_path, monkeypatch):
    """A copy of the sources: editing catenary_model/fe/dynamics.py rebuilds CatenaryASM2
    (which bundles catenary_model) and leaves Pantograph3Mass (pantograph_model only) as it is."""
    root = tmp_path / "repo"
    for pkg in ("catenary_model", "pantograph_model", "fmus"):
        shutil.copytree(build.REPO_ROOT / pkg, root / pkg, ignore=shutil.ignore_patterns("__pycache__", "build"))
    monkeypatch.setattr(build, "REPO_ROOT", root)
    monkeypatch.setattr(build, "FMU_SRC", root / "fmus")
    out = tmp_path / "fmus"
    cat, pan = build.FMU_SPECS["CatenaryASM2"], build.FMU_SPECS["Pantograph3Mass"]
    assert root / "catenary_model" / "fe" / "dynamics.py" in build.source_files(cat)
    assert build.build_fmu(cat, out)[1] and build.build_fmu(pan, out)[1]  # first build
    assert not build.build_fmu(cat, out)[1] and not build.build_fmu(pan, out)[1]  # up to date
    with open(root / "catenary_model" / "fe" / "dynamics.py", "a") as f:
        f.write("\n# edited\n")
    assert build.build_fmu(cat, out)[1]  # rebuilt
    assert not build.build_fmu(pan, out)[1]  # does not bundle it
