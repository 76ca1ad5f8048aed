"""Native FMUs: the ASM2 catenary and the lumped pantographs as FMI 2.0 source FMUs in C.

A native FMU carries its C99 sources (``sources/``: ``fmus/native``'s files, the generated
``pcosim_export.h``/``.c`` and the FMI 2.0 headers fmpy ships) and a binary compiled for this
platform; it needs no Python. Its variables are those of the pythonfmu FMU of the same name
(the same table), with three differences in what may change at run time:

* ``CatenaryASM2``: the receptances are fitted here, at export, for the string, the speed,
  the number of pantographs and their offsets, and written into the source as modes (poles,
  residues, delays); the initial height becomes a table. Those parameters keep their names
  and have the exported values as start values; initialisation refuses any other value.
  ``F_mean``, ``x_start`` and ``input_interpolation`` stay free.
* ``Pantograph3Mass``, ``Pantograph2Mass`` and a chain read from a pantograph TOML file:
  only the number of masses is fixed; every parameter stays free.

The export records what it fixed in the model description (``VendorAnnotations``) and in
``documentation/`` (``index.html``, ``export.json``). FMUs are cached by a digest of
everything they are made from: the sources and the values fixed at export (:mod:`.cache`).
"""
from __future__ import annotations

import hashlib
import html
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

import pcosim_fmus
from pcosim_base import InputError

from .build import FMU_SPECS, BASE_UNITS, load_fmu_class, write_model_structure
from .cache import cache_folder, offer_fit_store
from .native_stamps import input_key, restamp, stamp

#: The longest model identifier an export takes: it names the FMU file, its binary and C
#: symbols, which file systems and linkers bound (255 bytes for a file name)
MAX_IDENTIFIER = 64

__all__ = ["NATIVE_FMUS", "NativeExport", "export_native", "native_scenario", "native_sources",
           "compile_sources", "fmi_headers", "COMPILE_FLAGS", "CATENARY_FIXED"]

NATIVE_SRC = pcosim_fmus.NATIVE_DIR

#: The FMUs that have a native version, and the model file of each.
NATIVE_FMUS = {"CatenaryASM2": "pcosim_catenary_asm2.c", "Pantograph3Mass": "pcosim_pantograph.c",
               "Pantograph2Mass": "pcosim_pantograph.c"}

#: The catenary parameters the native export fixes (the fit and the height table depend on them).
CATENARY_FIXED = ("T", "k", "mu", "alpha", "beta", "speed", "n_pantographs", "L", "offsets", "z0_file",
                  "z0_harmonics", "span_length", "z0_mean", "fit_tolerance")

#: Compiler flags of the binary built at export: C99, every warning an error.
COMPILE_FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-fPIC", "-shared")

_FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
_KIND = {"input": 1, "output": 2, "local": 2}  # parameters: 3 fixed, 4 tunable


@dataclass(frozen=True)
class NativeExport:
    """What one export was made of: the FMU's identifier, the Python FMU whose variables it
    has, its variable table (start values set), the values fixed at export, the C data."""

    identifier: str
    base: str
    table: list
    dependencies: dict
    fixed: dict
    description: str
    data_c: str
    data_h: str
    model_file: str
    record: dict


def native_sources(model_file: str) -> list[Path]:
    """The hand-written C files a native FMU with this model file is made of."""
    files = [NATIVE_SRC / "pcosim_fmi2.c", NATIVE_SRC / "pcosim_model.h", NATIVE_SRC / model_file]
    if model_file == "pcosim_pantograph.c":
        files += [NATIVE_SRC / "pcosim_linalg.c", NATIVE_SRC / "pcosim_linalg.h"]
    return files


def fmi_headers() -> list[Path]:
    """The FMI 2.0 headers fmpy ships (``fmpy/c-code``)."""
    import fmpy
    root = Path(fmpy.__file__).parent / "c-code"
    return [root / h for h in _FMI_HEADERS]


def _c_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", name.replace("[", "_").replace("]", ""))


def _c_double(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else ("(1.0/0.0)" if x > 0 else "(-1.0/0.0)")


def _c_string(text: str) -> str:
    """A C string literal of ``text`` (UTF-8; anything but plain ASCII as octal escapes)."""
    safe = set(b"abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 .,:;-_+=/()[]{}<>#*&%$@!'")
    return '"' + "".join(chr(b) if b in safe else f"\\{b:03o}" for b in text.encode("utf-8")) + '"'


def _type_of(start) -> str:
    return {float: "Real", int: "Integer", str: "String"}[type(start)]


def _coerce(fmu: str, name: str, start, value):
    """``value`` as the type of the variable whose start value is ``start``, or InputError."""
    kind = _type_of(start)
    if kind == "Real" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if kind == "Integer" and isinstance(value, int) and not isinstance(value, bool):
        return int(value)
    if kind == "String" and isinstance(value, str):
        return value
    raise InputError(f"{fmu}: parameter '{name}' must be {'an' if kind == 'Integer' else 'a'} {kind} "
                     f"(got {value!r})")


def _apply(fmu: str, table: list, parameters: dict) -> list:
    """The table with the given parameters as start values (unknown names refused)."""
    params = {row[0]: row for row in table if row[1] == "parameter"}
    unknown = sorted(set(parameters) - set(params))
    if unknown:
        raise InputError(f"{fmu}: unknown parameter(s) {unknown}; its parameters are {sorted(params)}")
    out = []
    for row in table:
        if row[0] in parameters:
            row = row[:5] + (_coerce(fmu, row[0], row[5], parameters[row[0]]),)
        out.append(row)
    return out


def _slave(cls, table):
    """A Python instance of the pythonfmu FMU class with the table's start values."""
    from pcosim_fmus.variables import attribute_name
    slave = cls(instance_name="pcosim-export")
    for name, caus, *_, start in table:
        if caus == "parameter":
            setattr(slave, attribute_name(name), start)
    return slave


def _c_tables(table: list, fixed: set) -> tuple[list, list]:
    """The generated header's variable indices and the data file's variable metadata."""
    h, c = [], []
    groups = {"Real": [], "Integer": [], "String": []}
    for row in table:
        groups[_type_of(row[5])].append(row)
    for kind, letter, ctype in (("Real", "R", "double"), ("Integer", "I", "int"), ("String", "S", "char *")):
        rows = groups[kind]
        h.append(f"#define PC_N{letter} {len(rows)}")
        for vr, row in enumerate(rows):
            h.append(f"#define PC_{letter}_{_c_name(row[0])} {vr}")
        size = max(len(rows), 1)
        low = letter.lower()
        h.append(f"extern const char *const pc_{low}_names[{size}];")
        h.append(f"extern const unsigned char pc_{low}_kind[{size}];")
        h.append(f"extern const unsigned char pc_{low}_fixed[{size}];")
        h.append(f"extern const {ctype} pc_{low}_start[{size}];")
        names = [_c_string(r[0]) for r in rows] or ['""']
        kinds = [str(_KIND.get(r[1], 4 if r[2] == "tunable" else 3)) for r in rows] or ["0"]
        fix = [str(int(r[0] in fixed)) for r in rows] or ["0"]
        if kind == "Real":
            starts = [_c_double(r[5]) for r in rows] or ["0.0"]
        elif kind == "Integer":
            starts = [str(r[5]) for r in rows] or ["0"]
        else:
            starts = [_c_string(r[5]) for r in rows] or ['""']
        c.append(f"const char *const pc_{low}_names[{size}] = {{{', '.join(names)}}};")
        c.append(f"const unsigned char pc_{low}_kind[{size}] = {{{', '.join(kinds)}}};")
        c.append(f"const unsigned char pc_{low}_fixed[{size}] = {{{', '.join(fix)}}};")
        c.append(f"const {ctype} pc_{low}_start[{size}] = "
                 f"{{{', '.join(starts)}}};")
        if kind == "Real":
            units = [_c_string(r[3]) for r in rows] or ['""']
            h.append(f"extern const char *const pc_r_units[{size}];")
            c.append(f"const char *const pc_r_units[{size}] = {{{', '.join(units)}}};")
    return h, c


def _doubles(values) -> str:
    items = [_c_double(v) for v in values]
    return ",\n    ".join(", ".join(items[i:i + 4]) for i in range(0, len(items), 4))


def _catenary_data(data: dict) -> tuple[list, list, dict]:
    """The C declarations and definitions of a CatenaryASM2's export data, and its record."""
    import numpy as np

    model = data["model"]
    x0, dx, z0, span = data["z0_table"]
    modes = model.modes()
    a, c = modes["a"], modes["c"]
    n_tab = len(z0) - 1
    h = [f"#define PC_N_POINTS {model.n}", f"#define PC_N_MODES {a.size}", f"#define PC_Z0_N {n_tab}",
         f"extern const double pc_mode_a[{2 * a.size}];", f"extern const double pc_mode_c[{2 * a.size}];",
         f"extern const double pc_mode_tau[{a.size}];", f"extern const int pc_mode_in[{a.size}];",
         f"extern const int pc_mode_out[{a.size}];", f"extern const double pc_offsets[{model.n}];",
         f"extern const double pc_z0[{n_tab + 1}];",
         "extern const double pc_z0_x0, pc_z0_dx, pc_z0_span;"]
    inter = lambda z: np.column_stack([z.real, z.imag]).ravel()  # noqa: E731
    body = [f"const double pc_mode_a[{2 * a.size}] = {{\n    {_doubles(inter(a))}}};",
            f"const double pc_mode_c[{2 * a.size}] = {{\n    {_doubles(inter(c))}}};",
            f"const double pc_mode_tau[{a.size}] = {{\n    {_doubles(modes['tau'])}}};",
            f"const int pc_mode_in[{a.size}] = {{{', '.join(str(int(i)) for i in modes['inp'])}}};",
            f"const int pc_mode_out[{a.size}] = {{{', '.join(str(int(i)) for i in modes['out'])}}};",
            f"const double pc_offsets[{model.n}] = {{{_doubles(model.offsets)}}};",
            f"const double pc_z0[{n_tab + 1}] = {{\n    {_doubles(z0)}}};",
            f"const double pc_z0_x0 = {_c_double(x0)};",
            f"const double pc_z0_dx = {_c_double(dx)};",
            f"const double pc_z0_span = {_c_double(span)};"]
    fits = {name: {"poles": int(f.model.poles.size), "delay_s": float(f.delay), "max_error": float(f.max_error)}
            for name, f in model.fits.items()}
    record = {"modes": int(a.size), "delayed_modes": int(np.count_nonzero(np.asarray(modes["tau"]) > 0)),
              "points": int(model.n), "offsets_m": [float(d) for d in model.offsets],
              "z0_table": {"points": n_tab, "spacing_m": float(dx), "span_m": float(span)},
              "fits": fits}
    return h, body, record


def _prepare(name: str, parameters: dict, pantograph: str | Path | None, identifier: str | None) -> NativeExport:
    """Check the parameters, fit what is fixed at export and write the generated C."""
    if pantograph is not None:
        base = "Pantograph3Mass"
        ident = identifier or _c_name(Path(pantograph).stem)
        from pcosim_fmus.lumped import lumped_class
        cls = lumped_class(ident, pantograph)
    elif name in NATIVE_FMUS:
        base, ident = name, identifier or name
        cls = load_fmu_class(FMU_SPECS[name])
    else:
        raise InputError(f"unknown native FMU {name!r}; pcosim exports {sorted(NATIVE_FMUS)} natively, "
                         f"or a lumped pantograph from a TOML file")
    _check_identifier(ident)
    table = _apply(ident, list(cls.TABLE), parameters)
    slave = _slave(cls, table)
    model_file = NATIVE_FMUS.get(base, "pcosim_pantograph.c")
    from pcosim_fmus.catenary_ports import MAX_PANTOGRAPHS
    from pcosim_fmus.variables import INPUT_LIMIT
    c: list[str] = []
    fixed: dict = {}
    try:
        data = slave.export_data()
    except ValueError as exc:
        raise InputError(f"{ident}: {exc}") from None
    if base == "CatenaryASM2":
        fixed = {row[0]: row[5] for row in table if row[0] in CATENARY_FIXED}
        ch, cc, record = _catenary_data(data)
        h = [f"#define PC_MAX_STATIC_UPLIFT {_c_double(data['max_mean_force'])}",
             f"#define PC_MAX_PANTOGRAPHS {MAX_PANTOGRAPHS}"] + ch
        c += cc
    else:
        h = [f"#define PC_MAX_STATIC_UPLIFT {_c_double(data['max_static_uplift'])}",
             f"#define PC_N_MASSES {data['n_masses']}"]
        record = {"masses": data["n_masses"]}
    vh, vc = _c_tables(table, set(fixed))
    data_c = "\n".join(["/* Generated by pcosim's native export. */", '#include "pcosim_export.h"', "", *vc, *c, ""])
    # the GUID names this model: its identifier, variables, start values and C data
    digest = hashlib.sha256(data_c.encode()).hexdigest()
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"pcosim:{ident}:{digest}")) + "}"
    head = [f'#define PC_MODEL_IDENTIFIER "{ident}"', f'#define PC_GUID "{guid}"',
            f"#define PC_INPUT_LIMIT {_c_double(INPUT_LIMIT)}",
            "#define PC_INPUT 1", "#define PC_OUTPUT 2", "#define PC_FIXED 3", "#define PC_TUNABLE 4"]
    data_h = "\n".join(["/* Generated by pcosim's native export: the variables and the values fixed at export. */",
                        "#ifndef PCOSIM_EXPORT_H", "#define PCOSIM_EXPORT_H", *head, *h, *vh, "#endif", ""])
    record = {"fmu": ident, "like": base, "guid": guid, "fixed_at_export": fixed, **record}
    return NativeExport(ident, base, table, dict(cls.DEPENDENCIES), fixed, cls.description, data_c, data_h,
                        model_file, record)


def _check_identifier(ident: str) -> None:
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", ident) or len(ident) > MAX_IDENTIFIER:
        shown = repr(ident) if len(ident) <= 80 else f"{ident[:40]!r}... ({len(ident)} characters)"
        raise InputError(f"the model identifier {shown} must be a C identifier (letters, digits, '_') of at "
                         f"most {MAX_IDENTIFIER} characters")


def _model_description(ex: NativeExport, sources: list[str]) -> bytes:
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": ex.identifier, "guid": ex.record["guid"],
        "description": f"{ex.description} (native C)", "author": "pcosim", "generationTool": "pcosim native export",
        "variableNamingConvention": "flat", "numberOfEventIndicators": "0"})
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": ex.identifier, "needsExecutionTool": "false",
        # delay lines (the responses between pantographs) hold the inputs of equal steps
        "canHandleVariableCommunicationStepSize": "false" if ex.record.get("delayed_modes") else "true",
        "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "false", "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true", "providesDirectionalDerivative": "false"})
    sf = ET.SubElement(cs, "SourceFiles")
    for s in sources:
        ET.SubElement(sf, "File", {"name": s})
    used = []
    for row in ex.table:
        if isinstance(row[5], float) and row[3] and row[3] not in used:
            used.append(row[3])
    if used:
        ud = ET.SubElement(root, "UnitDefinitions")
        for u in used:
            kg, m, s = BASE_UNITS[u]
            ET.SubElement(ET.SubElement(ud, "Unit", {"name": u}), "BaseUnit",
                          {k: str(v) for k, v in (("kg", kg), ("m", m), ("s", s)) if v})
    lc = ET.SubElement(root, "LogCategories")
    ET.SubElement(lc, "Category", {"name": "logStatusError", "description": "refused calls and failed steps"})
    ET.SubElement(lc, "Category", {"name": "logAll", "description": "every message"})
    va = ET.SubElement(ET.SubElement(root, "VendorAnnotations"), "Tool", {"name": "pcosim"})
    ex_el = ET.SubElement(va, "NativeExport", {"like": ex.base})
    for pname, value in ex.fixed.items():
        ET.SubElement(ex_el, "Fixed", {"name": pname, "value": repr(value) if isinstance(value, float) else str(value)})
    mv = ET.SubElement(root, "ModelVariables")
    index, counters = {}, {"Real": 0, "Integer": 0, "String": 0}
    for i, (vname, caus, var, unit, desc, start) in enumerate(ex.table, start=1):
        kind = _type_of(start)
        index[vname] = i
        attrs = {"name": vname, "valueReference": str(counters[kind]), "description": desc, "causality": caus}
        counters[kind] += 1
        if caus == "parameter":
            attrs.update(variability=var, initial="exact")
        elif caus == "input":
            attrs.update(variability="continuous" if kind == "Real" else "discrete")
        else:
            attrs.update(variability="continuous" if kind == "Real" else "discrete", initial="calculated")
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        tattrs = {}
        if caus != "output":
            tattrs["start"] = repr(start) if kind == "Real" else str(start)
        if kind == "Real" and unit:
            tattrs["unit"] = unit
        ET.SubElement(sv, kind, tattrs)
    write_model_structure(ET.SubElement(root, "ModelStructure"), ex.table, ex.dependencies, index)
    return parseString(ET.tostring(root, "UTF-8")).toprettyxml(encoding="UTF-8", indent="  ")


def _documentation(ex: NativeExport) -> str:
    rows = "\n".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(repr(v))}</td></tr>" for k, v in ex.fixed.items())
    fixed = (f"<p>Fixed at export (the FMU refuses other values at initialisation):</p>\n"
             f"<table><tr><th>parameter</th><th>value</th></tr>\n{rows}\n</table>") if ex.fixed else \
        "<p>Only the number of masses is fixed at export; every parameter can be set.</p>"
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{ex.identifier}</title></head><body>\n"
            f"<h1>{ex.identifier} (native pcosim FMU)</h1>\n<p>{html.escape(ex.description)}. The C99 sources "
            f"are in <code>sources/</code>; the same variables as pcosim's pythonfmu FMU {ex.base}.</p>\n{fixed}\n"
            f"<pre>{html.escape(json.dumps(ex.record, indent=2))}</pre>\n</body></html>\n")


def compile_sources(sources_dir: Path, identifier: str, out: Path, cc: str | None = None) -> Path:
    """Compile a native FMU's ``sources/`` into the shared library ``out`` with the system C
    compiler (``$CC`` or ``cc``) and :data:`COMPILE_FLAGS`; a warning fails it."""
    cc = cc or os.environ.get("CC", "cc")
    files = sorted(str(p) for p in Path(sources_dir).glob("*.c"))
    cmd = [cc, *COMPILE_FLAGS, f"-I{sources_dir}", "-o", str(out), *files, "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError:
        raise InputError(f"no C compiler '{cc}' to build {identifier}'s binary (set CC, or export the sources "
                         f"only with compile=False)") from None
    if proc.returncode != 0 or proc.stderr.strip():
        raise RuntimeError(f"compiling {identifier} failed ({' '.join(cmd)}):\n{proc.stderr}")
    return out


def _digest(ex: NativeExport) -> str:
    h = hashlib.sha256(json.dumps(ex.record, sort_keys=True, default=str).encode())
    h.update(ex.data_c.encode())
    h.update(ex.data_h.encode())
    for f in native_sources(ex.model_file) + [Path(__file__)]:
        h.update(f.read_bytes())
    return h.hexdigest()


def _platform() -> str:
    import fmpy
    return fmpy.platform


def export_native(name: str = "", parameters: dict | None = None, out_dir: str | Path | None = None,
                  pantograph: str | Path | None = None, identifier: str | None = None,
                  compile: bool = True, force: bool = False) -> Path:
    """Write the native FMU ``name`` (one of :data:`NATIVE_FMUS`; or, with ``pantograph``, the
    lumped chain of that TOML file) with ``parameters`` ({FMI name: value}) into ``out_dir``
    (default: its folder in the cache) as ``<identifier>.fmu``, compiled for this platform
    unless ``compile`` is False. An FMU exported from the same inputs (:func:`~.native_stamps.input_key`:
    no fit is made to know them) is reused, unless ``force``. Bad parameters raise
    InputError (one line)."""
    parameters = dict(parameters or {})
    if identifier is not None:  # before any folder is made
        _check_identifier(identifier)
    key = input_key(name, parameters, pantograph, identifier, compile, [Path(__file__), *fmi_headers()])
    if out_dir:
        out = Path(out_dir)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"the FMU folder '{out}' cannot be created: {exc.strerror}") from None
    else:
        out = cache_folder("native", key)
    if not force:
        for fmu in out.glob("*.fmu"):
            if stamp(fmu, "inputs_sha256") == key:
                return fmu
    offer_fit_store()
    pcosim_fmus.use_the_fit_store_named()  # the fits made here for the data fixed at export
    ex = _prepare(name, parameters, pantograph, identifier)
    digest = _digest(ex) + ("" if compile else "-sources")
    target = out / f"{ex.identifier}.fmu"
    if not force and target.exists() and stamp(target) == digest:
        restamp(target, key)
        return target
    tmp = Path(tempfile.mkdtemp(prefix=f".{ex.identifier}.", suffix=".partial", dir=out))
    try:
        src = tmp / "sources"
        src.mkdir()
        for f in native_sources(ex.model_file) + fmi_headers():
            shutil.copy(f, src / f.name)
        (src / "pcosim_export.h").write_text(ex.data_h)
        (src / "pcosim_export.c").write_text(ex.data_c)
        c_files = sorted(p.name for p in src.glob("*.c"))
        (tmp / "modelDescription.xml").write_bytes(_model_description(ex, c_files))
        doc = tmp / "documentation"
        doc.mkdir()
        (doc / "index.html").write_text(_documentation(ex))
        (doc / "export.json").write_text(json.dumps({**ex.record, "sources_sha256": digest, "inputs_sha256": key},
                                                    indent=2))
        if compile:
            lib = tmp / "binaries" / _platform()
            lib.mkdir(parents=True)
            suffix = {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")
            compile_sources(src, ex.identifier, lib / f"{ex.identifier}{suffix}")
        partial = tmp / "fmu.zip"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            for f in sorted(tmp.rglob("*")):
                if f.is_file() and f != partial:
                    z.write(f, f.relative_to(tmp).as_posix())
        partial.replace(target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return target


def native_scenario(scenario, out_dir: str | Path | None = None, log=None):
    """The scenario with each instance of a pcosim FMU that has a native version
    (:data:`NATIVE_FMUS`) swapped for that native FMU, exported with the instance's
    parameters (into the cache, or into a folder per parameter set under ``out_dir``; reused
    while up to date). Other instances stay as they are."""
    from dataclasses import replace

    insts = []
    for inst in scenario.instances:
        if inst.fmu not in NATIVE_FMUS:
            insts.append(inst)
            continue
        folder = None
        if out_dir:
            key = hashlib.sha256(json.dumps([inst.fmu, sorted(inst.parameters.items())], default=str).encode())
            folder = Path(out_dir) / key.hexdigest()[:16]
        try:
            path = export_native(inst.fmu, inst.parameters, out_dir=folder)
        except InputError as exc:
            raise InputError(f"instance '{inst.name}': {exc}") from None
        if log:
            log(f"native {inst.name}: {path}")
        insts.append(replace(inst, fmu=str(path.resolve())))
    return replace(scenario, instances=tuple(insts))
