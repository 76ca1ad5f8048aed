"""The FMU build: a digest of every bundled source decides what is rebuilt, and the sources
are found through the packages, wherever they are installed."""
import shutil

from orchestrator import build


def test_a_change_inside_a_subpackage_rebuilds_the_fmus_that_bundle_it(tmp_path, monkeypatch):
    """A copy of the sources: editing catenary_model/fe/dynamics.py rebuilds CatenaryASM2
    (which bundles catenary_model) and leaves Pantograph3Mass (pantograph_model only) as it is."""
    root = tmp_path / "site"
    for pkg in ("pcosim_base", "catenary_model", "pantograph_model", "pcosim_fmus"):
        shutil.copytree(build.package_dir(pkg), root / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(build, "package_dir", lambda name: root / name)
    out = tmp_path / "fmus"
    cat, pan = build.FMU_SPECS["CatenaryASM2"], build.FMU_SPECS["Pantograph3Mass"]
    assert ("catenary_model/fe/dynamics.py", root / "catenary_model" / "fe" / "dynamics.py") in build.source_files(cat)
    assert build.build_fmu(cat, out)[1] and build.build_fmu(pan, out)[1]  # first build
    assert not build.build_fmu(cat, out)[1] and not build.build_fmu(pan, out)[1]  # up to date
    with open(root / "catenary_model" / "fe" / "dynamics.py", "a") as f:
        f.write("\n# edited\n")
    assert build.build_fmu(cat, out)[1]  # rebuilt
    assert not build.build_fmu(pan, out)[1]  # does not bundle it


def test_the_fmus_bundle_the_packages_under_their_import_names(fmu_dir):
    """Each FMU's resources hold its script, pcosim_base, pcosim_fmus (its shared modules, not
    the other FMUs' scripts nor the C sources) and its models, by their import names."""
    import zipfile
    with zipfile.ZipFile(fmu_dir / "CatenaryASM2.fmu") as z:
        names = set(z.namelist())
    assert "resources/pcosim_catenary_asm2.py" in names
    for f in ("pcosim_base/stepping.py", "pcosim_fmus/call_rules.py", "pcosim_fmus/wrapper.py",
              "catenary_model/realization/stepper.py", "pantograph_model/dynamics.py"):
        assert f"resources/{f}" in names, f
    assert not any(n.startswith("resources/pcosim_fmus/pcosim_") or "/native/" in n for n in names)
    with zipfile.ZipFile(fmu_dir / "Pantograph3Mass.fmu") as z:
        assert not any(n.startswith("resources/catenary_model/") for n in z.namelist())


def test_the_default_build_goes_to_the_cache_keyed_by_the_sources(tmp_path, monkeypatch):
    """Without a folder the FMUs go to $PCOSIM_CACHE/fmus/<digest>/ (never into the package);
    a second call finds them up to date there."""
    monkeypatch.setenv("PCOSIM_CACHE", str(tmp_path / "cache"))
    paths = build.build_fmus(names=["Pantograph2Mass"], log=None)
    p = paths["Pantograph2Mass"]
    digest = build.source_digest(p)
    assert p == tmp_path / "cache" / "fmus" / digest[:16] / "Pantograph2Mass.fmu"
    assert not build.build_fmu(build.FMU_SPECS["Pantograph2Mass"])[1]
