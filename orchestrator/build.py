"""Build the pcosim FMUs with pythonfmu (``pcosim build``), rebuilding only what changed.

Each FMU bundles its script, the FMU layer's shared modules (``pcosim_fmus``), the base
layer and the model packages it needs (with their subpackages), so a host needs only Python
with numpy and scipy. The sources are found through the installed packages, never through a
checkout's paths, and the FMUs are built into the user's cache (:mod:`.cache`) unless a
folder is given. pythonfmu leaves units and most of the model structure out of
modelDescription.xml; the build adds them from the FMU class's variable table: ``unit``
attributes with their ``UnitDefinitions``, ``Outputs`` with their direct dependencies and
``InitialUnknowns``. The result must pass ``fmpy.validation.validate_fmu``.
"""
from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import shutil
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

import pcosim_fmus
from pcosim_base import InputError

from .cache import cache_folder

__all__ = ["FMU_SPECS", "FmuSpec", "build_fmus", "build_fmu", "resolve_fmus", "source_files", "source_digest",
           "package_dir", "BASE_UNITS", "load_fmu_class", "write_model_structure"]

#: The packages every FMU bundles besides its models: the base layer and the FMU layer.
ALWAYS_BUNDLED = ("pcosim_base", "pcosim_fmus")


@dataclass(frozen=True)
class FmuSpec:
    name: str  # modelIdentifier = class name
    script: str  # a script of pcosim_fmus (its file name), or an absolute path
    packages: tuple[str, ...]  # the model packages bundled as resources
    variable_step: bool = True


FMU_SPECS = {
    "Pantograph3Mass": FmuSpec("Pantograph3Mass", pcosim_fmus.SCRIPTS["Pantograph3Mass"], ("pantograph_model",)),
    "Pantograph2Mass": FmuSpec("Pantograph2Mass", pcosim_fmus.SCRIPTS["Pantograph2Mass"], ("pantograph_model",)),
    "CatenaryASM2": FmuSpec("CatenaryASM2", pcosim_fmus.SCRIPTS["CatenaryASM2"],
                            ("catenary_model", "pantograph_model")),
    "CatenaryFE": FmuSpec("CatenaryFE", pcosim_fmus.SCRIPTS["CatenaryFE"], ("catenary_model", "pantograph_model")),
}

#: base-unit exponents (kg, m, s) of the units the FMUs use
BASE_UNITS = {"m": (0, 1, 0), "N": (1, 1, -2), "kg": (1, 0, 0), "N.s/m": (1, 0, -1), "N/m": (1, 0, -2),
              "N/m2": (1, -1, -2), "kg/m": (1, -1, 0), "1/s": (0, 0, -1), "s": (0, 0, 1), "m/s": (0, 1, -1),
              "m/N": (-1, 0, 2), "1": (0, 0, 0)}


def package_dir(name: str) -> Path:
    """The folder of the importable package ``name`` (installed, or a checkout's)."""
    spec = importlib.util.find_spec(name)
    return Path(spec.origin).resolve().parent


def _script(spec: FmuSpec) -> Path:
    p = Path(spec.script)
    return p if p.is_absolute() else package_dir("pcosim_fmus") / p


def source_files(spec: FmuSpec) -> list[tuple[str, Path]]:
    """Every file an FMU is built from, as (its path inside the FMU's resources, the file):
    its script, the Python and TOML files of the bundled packages in every subpackage (of
    the FMU layer its shared modules, not the other FMUs' scripts or the C sources)."""
    files = [(_script(spec).name, _script(spec))]
    scripts = set(pcosim_fmus.SCRIPTS.values())
    for pkg in ALWAYS_BUNDLED + spec.packages:
        root = package_dir(pkg)
        if pkg == "pcosim_fmus":
            found = [f for f in root.glob("*.py") if f.name not in scripts]
        else:
            found = [f for f in root.rglob("*") if f.suffix in (".py", ".toml") and "__pycache__" not in f.parts]
        files += [(f"{pkg}/{f.relative_to(root).as_posix()}", f) for f in sorted(found)]
    return files


def _digest(spec: FmuSpec) -> str:
    """The digest of everything an FMU is made of: pythonfmu's version, this builder and
    each bundled file by its name inside the FMU (the same wherever pcosim is installed)."""
    import pythonfmu
    h = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}".encode())
    h.update(Path(__file__).read_bytes())
    for name, f in source_files(spec):
        h.update(name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def source_digest(fmu: Path) -> str | None:
    """The source digest an FMU was built from; None for a file that is no FMU of this build
    (missing, unreadable, without a stamp): it is then rebuilt."""
    try:
        with zipfile.ZipFile(fmu) as z:
            return json.loads(z.read("resources/pcosim_build.json"))["sources_sha256"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def load_fmu_class(spec: FmuSpec):
    """The pythonfmu class of an FMU, imported from its script (its variable table and more)."""
    if not Path(spec.script).is_absolute():
        return getattr(importlib.import_module(f"pcosim_fmus.{Path(spec.script).stem}"), spec.name)
    mod_spec = importlib.util.spec_from_file_location(f"_pcosim_build_{spec.name}", _script(spec))
    mod = importlib.util.module_from_spec(mod_spec)
    mod_spec.loader.exec_module(mod)
    return getattr(mod, spec.name)


def write_model_structure(ms, table, dependencies, index_of) -> None:
    """Fill the ``ModelStructure`` element ``ms``: every output of ``table`` in ``Outputs``,
    with the direct dependencies ``dependencies`` gives ({output: [variables]}; an output
    it does not name depends on every input), and in ``InitialUnknowns``; ``index_of`` maps
    a name to its 1-based position in ``ModelVariables``."""
    outputs = [row[0] for row in table if row[1] == "output"]
    out_el = ET.SubElement(ms, "Outputs")
    for name in outputs:
        deps = dependencies.get(name, None)
        attrs = {"index": str(index_of[name])}
        if deps is not None:
            attrs["dependencies"] = " ".join(str(index_of[d]) for d in deps)
            if deps:
                attrs["dependenciesKind"] = " ".join("dependent" for _ in deps)
        ET.SubElement(out_el, "Unknown", attrs)
    init_el = ET.SubElement(ms, "InitialUnknowns")
    for name in outputs:
        ET.SubElement(init_el, "Unknown", {"index": str(index_of[name])})


def complete_model_description(xml_text: bytes, table, dependencies) -> bytes:
    """Add units, UnitDefinitions, Outputs dependencies and InitialUnknowns to pythonfmu's XML."""
    root = ET.fromstring(xml_text)
    units = {row[0]: row[3] for row in table}
    used = []
    index_of = {}
    for i, sv in enumerate(root.find("ModelVariables").findall("ScalarVariable"), start=1):
        name = sv.get("name")
        index_of[name] = i
        unit = units.get(name, "")
        real = sv.find("Real")
        if real is not None and unit:
            real.set("unit", unit)
            if unit not in used:
                used.append(unit)
    if used:
        ud = ET.Element("UnitDefinitions")
        for u in used:
            el = ET.SubElement(ud, "Unit", name=u)
            kg, m, s = BASE_UNITS[u]
            attrs = {k: str(v) for k, v in (("kg", kg), ("m", m), ("s", s)) if v}
            ET.SubElement(el, "BaseUnit", attrs)
        pos = list(root).index(root.find("CoSimulation")) + 1
        root.insert(pos, ud)
    ms = root.find("ModelStructure")
    for child in list(ms):
        ms.remove(child)
    write_model_structure(ms, table, dependencies, index_of)
    for el in root.iter():  # drop pythonfmu's indentation so the pretty printer starts clean
        if el.text is not None and not el.text.strip():
            el.text = None
        if el.tail is not None and not el.tail.strip():
            el.tail = None
    return parseString(ET.tostring(root, "UTF-8")).toprettyxml(encoding="UTF-8", indent="\t")


def _stage(spec: FmuSpec, folder: Path) -> tuple[Path, list[Path]]:
    """Copy the FMU's sources into ``folder`` as they go into its resources: the script
    alone in a folder of its own (pythonfmu puts that folder on ``sys.path``), each bundled
    package under its import name. Returns (script, package folders)."""
    script_dir, lib = folder / "script", folder / "lib"
    script_dir.mkdir(parents=True)
    for name, f in source_files(spec):
        target = (script_dir / name) if "/" not in name else (lib / name)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(f, target)
    return script_dir / _script(spec).name, [lib / pkg for pkg in ALWAYS_BUNDLED + spec.packages]


def build_fmu(spec: FmuSpec, out_dir: Path | None = None, force: bool = False) -> tuple[Path, bool]:
    """Build one FMU into ``out_dir`` (default: its folder in the cache) unless an up-to-date
    one is there. Returns (path, built)."""
    from pythonfmu.builder import FmuBuilder

    digest = _digest(spec)
    if out_dir is None:
        out_dir = cache_folder("fmus", digest)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{spec.name}.fmu"
    if not force and target.exists() and source_digest(target) == digest:
        return target, False
    cls = load_fmu_class(spec)
    # a folder of its own: two processes building into the same folder must not collide
    tmp = Path(tempfile.mkdtemp(prefix=f".{spec.name}.", suffix=".partial", dir=out_dir))
    try:
        script, project = _stage(spec, tmp / "stage")
        path_before = list(sys.path)
        try:
            built = FmuBuilder.build_FMU(script, dest=tmp, project_files=project,
                                         needsExecutionTool=False, canGetAndSetFMUstate=True,
                                         canHandleVariableCommunicationStepSize=spec.variable_step)
        finally:
            sys.path[:] = path_before  # pythonfmu leaves the script's folder on it
        # rewrite the archive with the completed model description and the build stamp
        partial = tmp / "rewrite.fmu"
        with zipfile.ZipFile(built) as zin, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if "__pycache__" in item.filename:
                    continue
                if item.filename == "modelDescription.xml":
                    data = complete_model_description(data, cls.TABLE, cls.DEPENDENCIES)
                zout.writestr(item, data)
            zout.writestr("resources/pcosim_build.json",
                          json.dumps({"sources_sha256": digest, "fmu": spec.name}))
        partial.replace(target)  # atomic: a reader sees the old FMU or the new one
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return target, True


def resolve_fmus(scenario, build_dir: Path | None = None) -> dict[str, Path]:
    """{instance: FMU file} of a scenario: an instance's ``fmu`` is the name of a pcosim FMU
    (built into ``build_dir``, default the cache, if missing or out of date) or a path to any
    ``.fmu`` file (relative to the scenario's folder)."""
    from .scenario import ScenarioError

    paths = {}
    for inst in scenario.instances:
        if inst.fmu in FMU_SPECS:
            paths[inst.name] = build_fmus(build_dir, names=[inst.fmu], log=None)[inst.fmu]
            continue
        p = Path(inst.fmu)
        p = p if p.is_absolute() else scenario.base_dir / p
        if not p.is_file():
            raise ScenarioError(f"instance '{inst.name}': FMU file '{p}' does not exist (give a path "
                                f"or one of the built FMUs {sorted(FMU_SPECS)})")
        paths[inst.name] = p
    return paths


def build_fmus(out_dir: str | Path | None = None, names=None, force: bool = False,
               validate: bool = True, log=print) -> dict[str, Path]:
    """Build (or reuse) the FMUs named (default: all) into ``out_dir`` (default: the cache)
    and validate them with fmpy."""
    out = Path(out_dir) if out_dir else None
    if out is not None:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"the FMU folder '{out}' cannot be created: {exc.strerror}") from None
    names = list(FMU_SPECS) if names is None else list(names)
    unknown = [n for n in names if n not in FMU_SPECS]
    if unknown:
        raise InputError(f"unknown FMU(s) {unknown}; pcosim builds {list(FMU_SPECS)}")
    paths = {}
    for n in names:
        path, built = build_fmu(FMU_SPECS[n], out, force=force)
        if validate and built:
            from fmpy.validation import validate_fmu
            problems = validate_fmu(str(path))
            if problems:
                path.unlink()
                raise RuntimeError(f"{n}: fmpy.validation reports {problems}")
        if log:
            log(f"{'built ' if built else 'up to date'} {path}")
        paths[n] = path
    return paths
