"""Scenarios as SSP 1.0 archives (System Structure and Parameterization), for other masters.

:func:`export_ssp` writes an ``.ssp`` (a zip): ``SystemStructure.ssd`` with the components,
their connectors (with units), the connections (with their linear transformations), the
units and the default experiment; one parameter set ``resources/<instance>.ssv`` per
component, bound to it; and the FMUs in ``resources/``. What SSP has no place for (the
communication step, the coupling algorithm, the EN 50317 evaluation, the pantograph roles,
the recorded outputs) goes into an annotation of type :data:`ANNOTATION`, which other tools
ignore. :func:`load_ssp` reads such an archive, ours or another tool's, into a
:class:`~orchestrator.scenario.Scenario` (without our annotation: the defaults of
``[run]`` and ``[evaluation]``, the stop time of the default experiment).
"""
from __future__ import annotations

import atexit
import json
import os
import shutil
import tempfile
import zipfile
import zlib
from dataclasses import asdict, replace
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from pcosim_base import InputError

from .fmi import UnitDefinition, model_info, unit_definitions
from .output import make_folder
from .scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from .units import unit_conversion, value_factor

__all__ = ["export_ssp", "load_ssp", "load_system", "ANNOTATION", "PCOSIM_NS", "SSD_NS", "SSC_NS", "SSV_NS"]

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
#: The annotation type that carries what SSP has no element for: a JSON object in an element
#: ``Scenario`` of the namespace :data:`PCOSIM_NS`.
ANNOTATION = "org.pcosim.scenario"
PCOSIM_NS = "urn:pcosim:scenario"
_FMU_TYPE = "application/x-fmu-sharedlibrary"
_KINDS = {"input": "input", "output": "output", "parameter": "parameter"}

for _prefix, _ns in (("ssd", SSD_NS), ("ssc", SSC_NS), ("ssv", SSV_NS), ("pcosim", PCOSIM_NS)):
    ET.register_namespace(_prefix, _ns)


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _pretty(root: ET.Element) -> bytes:
    return parseString(ET.tostring(root, "UTF-8")).toprettyxml(encoding="UTF-8", indent="  ")


def _typed(parent: ET.Element, ns: str, ftype: str, value=None, unit: str = "") -> ET.Element:
    """The SSP type element of an FMI type (an Enumeration is given as its Integer value)."""
    tag = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean",
           "String": "String"}[ftype]
    el = ET.SubElement(parent, _q(ns, tag))
    if value is not None:
        el.set("value", ("true" if value else "false") if tag == "Boolean" else str(value))
    if unit and tag == "Real":
        el.set("unit", unit)
    return el


def _parameter_set(name: str, params: dict, variables: dict) -> bytes:
    root = ET.Element(_q(SSV_NS, "ParameterSet"), {"version": "1.0", "name": name})
    ps = ET.SubElement(root, _q(SSV_NS, "Parameters"))
    for pname, value in params.items():
        v = variables[pname]
        if v.type == "Enumeration" and isinstance(value, str):
            value = dict(v.items)[value]
        p = ET.SubElement(ps, _q(SSV_NS, "Parameter"), {"name": pname})
        _typed(p, SSV_NS, v.type, value, v.unit)
    return _pretty(root)


def export_ssp(scenario: Scenario | str | Path, out: str | Path, paths: dict[str, Path] | None = None,
               build_dir: str | Path | None = None) -> Path:
    """Write ``scenario`` (a :class:`Scenario`, a scenario file or a shipped name) as the SSP
    archive ``out`` with its FMUs: the files ``paths`` ({instance: FMU}) if given, else pcosim's
    own, built into ``build_dir`` (default: the cache) when needed."""
    from .build import resolve_fmus
    out = Path(out)
    if out.suffix != ".ssp":
        raise InputError(f"--out '{out}' must name an .ssp file")
    if not isinstance(scenario, Scenario):
        scenario = load_system(scenario)
    if paths is None:
        paths = resolve_fmus(scenario, Path(build_dir) if build_dir else None)
    scenario.validate(paths)
    root = ET.Element(_q(SSD_NS, "SystemStructureDescription"),
                      {"version": "1.0", "name": scenario.title or "pcosim system", "generationTool": "pcosim"})
    system = ET.SubElement(root, _q(SSD_NS, "System"), {"name": "pcosim"})
    elements = ET.SubElement(system, _q(SSD_NS, "Elements"))
    used = {i.name: [] for i in scenario.instances}
    for c in scenario.connections:
        (si, sv), (ti, tv) = c.split()
        used[si].append(sv)
        used[ti].append(tv)
    for ref in scenario.record + tuple(r for role in scenario.pantographs
                                       for r in (role.force, role.position, role.height, role.uplift) if r):
        inst, var = ref.split(".", 1)
        used[inst].append(var)
    units: dict[str, object] = {}
    files = {}
    for inst in scenario.instances:
        variables = model_info(paths[inst.name])[2]
        source = f"resources/{inst.name}_{Path(paths[inst.name]).name}"
        files[source] = Path(paths[inst.name])
        comp = ET.SubElement(elements, _q(SSD_NS, "Component"),
                             {"name": inst.name, "type": _FMU_TYPE, "source": source})
        conns = ET.SubElement(comp, _q(SSD_NS, "Connectors"))
        for var in dict.fromkeys(used[inst.name] + list(inst.parameters)):
            v = variables[var]
            kind = _KINDS.get(v.causality, "parameter")
            con = ET.SubElement(conns, _q(SSD_NS, "Connector"), {"name": var, "kind": kind})
            _typed(con, SSC_NS, v.type, unit=v.unit)
            if v.unit:
                units.setdefault(v.unit, unit_definitions(paths[inst.name]).get(v.unit))
        if inst.parameters:
            ssv = f"resources/{inst.name}.ssv"
            files[ssv] = _parameter_set(inst.name, inst.parameters, variables)
            pb = ET.SubElement(comp, _q(SSD_NS, "ParameterBindings"))
            ET.SubElement(pb, _q(SSD_NS, "ParameterBinding"), {"source": ssv})
    if scenario.connections:
        cs = ET.SubElement(system, _q(SSD_NS, "Connections"))
        for c in scenario.connections:
            (si, sv), (ti, tv) = c.split()
            con = ET.SubElement(cs, _q(SSD_NS, "Connection"), {"startElement": si, "startConnector": sv,
                                                              "endElement": ti, "endConnector": tv})
            if (c.factor, c.offset) != (1.0, 0.0):
                ET.SubElement(con, _q(SSC_NS, "LinearTransformation"),
                              {"factor": repr(c.factor), "offset": repr(c.offset)})
    defined = {n: u for n, u in units.items() if u is not None}
    if defined:
        us = ET.SubElement(root, _q(SSD_NS, "Units"))
        for name, u in defined.items():
            el = ET.SubElement(us, _q(SSC_NS, "Unit"), {"name": name})
            attrs = {k: str(e) for k, e in zip(("kg", "m", "s", "A", "K", "mol", "cd", "rad"), u.exponents) if e}
            if u.factor != 1.0:
                attrs["factor"] = repr(u.factor)
            if u.offset != 0.0:
                attrs["offset"] = repr(u.offset)
            ET.SubElement(el, _q(SSC_NS, "BaseUnit"), attrs)
    ET.SubElement(root, _q(SSD_NS, "DefaultExperiment"),
                  {"startTime": "0.0", "stopTime": repr(scenario.run.stop_time)})
    ann = ET.SubElement(ET.SubElement(root, _q(SSD_NS, "Annotations")), _q(SSC_NS, "Annotation"),
                        {"type": ANNOTATION})
    ET.SubElement(ann, _q(PCOSIM_NS, "Scenario")).text = json.dumps(_annotation(scenario))
    tmp = out.parent / f".{out.name}.partial-{os.getpid()}"  # written whole, then renamed
    make_folder(out.parent, "the folder of --out")
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("SystemStructure.ssd", _pretty(root))
            for name, content in files.items():
                if isinstance(content, Path):
                    z.write(content, name)
                else:
                    z.writestr(name, content)
        os.replace(tmp, out)
    except OSError as exc:
        if tmp.parent.is_dir():
            tmp.unlink(missing_ok=True)
        raise InputError(f"--out '{out}' cannot be written: {exc.strerror or exc}") from None
    return out


def _annotation(sc: Scenario) -> dict:
    run = asdict(sc.run)
    run["order"] = list(run["order"])
    return {"title": sc.title, "run": run, "evaluation": {k: v for k, v in asdict(sc.evaluation).items()
                                                          if v is not None},
            "pantographs": [{k: v for k, v in asdict(r).items() if v} for r in sc.pantographs],
            "record": list(sc.record)}


# --- reading -----------------------------------------------------------------------------------

#: The largest XML member read (a system description or a parameter set, not data).
MAX_XML_BYTES = 64 * 2 ** 20
#: The compression methods a member may use (zipfile's: stored, deflate, bzip2, LZMA).
_METHODS = {zipfile.ZIP_STORED: "stored", zipfile.ZIP_DEFLATED: "deflate", zipfile.ZIP_BZIP2: "bzip2",
            zipfile.ZIP_LZMA: "LZMA"}
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _info(z: zipfile.ZipFile, name: str, where: str) -> zipfile.ZipInfo:
    """The member ``name``, checked readable (KeyError when absent)."""
    info = z.getinfo(name)
    if info.flag_bits & 0x1:
        raise ScenarioError(f"{where}: member '{name}' is encrypted; pcosim reads unencrypted archives only")
    if info.compress_type not in _METHODS:
        raise ScenarioError(f"{where}: member '{name}' is compressed by method {info.compress_type} (e.g. 9 is "
                            f"deflate64), which pcosim cannot read; it reads {', '.join(_METHODS.values())}")
    return info


def _damaged(where: str, name: str, exc: Exception) -> ScenarioError:
    return ScenarioError(f"{where}: member '{name}' is damaged ({type(exc).__name__}: {exc})".splitlines()[0])


def _xml(z: zipfile.ZipFile, name: str, where: str) -> ET.Element:
    """The root element of the XML member ``name`` (KeyError when absent)."""
    info = _info(z, name, where)
    if info.file_size > MAX_XML_BYTES:
        raise ScenarioError(f"{where}: member '{name}' is {info.file_size} bytes; an XML description is at most "
                            f"{MAX_XML_BYTES} bytes here")
    try:
        data = z.read(name)
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
        raise _damaged(where, name, exc) from None
    try:
        return ET.fromstring(data)
    except ET.ParseError as exc:
        raise ScenarioError(f"{where}: member '{name}' is not valid XML: {exc}") from None


def _extract(z: zipfile.ZipFile, source: str, target: Path, where: str, component: str) -> Path:
    """The FMU ``source`` unpacked into ``target``, when there is room for it."""
    try:
        info = _info(z, source, where)
    except KeyError:
        raise ScenarioError(f"{where}: component '{component}' names the FMU '{source}', which the archive "
                            "does not contain") from None
    target.mkdir(parents=True, exist_ok=True)
    free = shutil.disk_usage(target).free
    if info.file_size > free:
        raise ScenarioError(f"{where}: the FMU '{source}' of component '{component}' is {info.file_size / 2**20:.1f} "
                            f"MiB unpacked, more than the {free / 2**20:.1f} MiB free in {target}; give a folder "
                            "with room (TMPDIR)")
    try:
        return Path(z.extract(info, target))
    except (zipfile.BadZipFile, zlib.error, EOFError) as exc:
        raise _damaged(where, source, exc) from None
    except OSError as exc:
        raise ScenarioError(f"{where}: the FMU '{source}' of component '{component}' cannot be unpacked into "
                            f"{target}: {exc.strerror or exc}") from None


def _number(el: ET.Element, attr: str, default, where: str, what: str) -> float:
    text = el.get(attr)
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise ScenarioError(f"{where}: {what} has {attr}={text!r}, which is not a number") from None


def _value(el: ET.Element):
    tag = el.tag.split("}")[-1]
    text = el.get("value")
    if text is None:
        raise ValueError(f"a {tag} parameter without a value")
    if tag == "Real":
        return float(text)
    if tag in ("Integer", "Enumeration"):
        return int(text) if tag == "Integer" else text
    if tag == "Boolean":
        return text.strip().lower() in ("true", "1")
    return text


def _unit_definitions(doc: ET.Element) -> dict[str, UnitDefinition]:
    """The units a parameter set defines (ssc:Unit with its ssc:BaseUnit)."""
    out = {}
    for u in doc.iter(_q(SSC_NS, "Unit")):
        b = u.find(_q(SSC_NS, "BaseUnit"))
        if u.get("name") and b is not None:
            try:
                out[u.get("name")] = UnitDefinition(u.get("name"), tuple(int(b.get(k, 0)) for k in _BASE),
                                                    float(b.get("factor", 1.0)), float(b.get("offset", 0.0)))
            except ValueError:
                continue  # a definition that is not one: the unit is then known by its name only
    return out


def _parameters(el: ET.Element, z: zipfile.ZipFile, where: str, component: str) -> dict:
    """The parameter values bound to a component, inline ParameterValues or .ssv files:
    name -> (value, unit or '', the units the set defines, where it was read)."""
    out = {}
    for pb in el.findall(f"{_q(SSD_NS, 'ParameterBindings')}/{_q(SSD_NS, 'ParameterBinding')}"):
        source = pb.get("source")
        prefix = pb.get("prefix", "")
        if source:
            try:
                doc = _xml(z, source, where)
            except KeyError:
                raise ScenarioError(f"{where}: component '{component}' binds parameters from '{source}', which "
                                    "the archive does not contain") from None
        else:
            inline = pb.find(_q(SSD_NS, "ParameterValues"))
            doc = inline.find(_q(SSV_NS, "ParameterSet")) if inline is not None else None
            if doc is None:
                continue
        defined = _unit_definitions(doc)
        for p in doc.iter(_q(SSV_NS, "Parameter")):
            name = p.get("name", "")
            for pre in (prefix, f"{component}."):
                if pre and name.startswith(pre):
                    name = name[len(pre):]
            typed = [c for c in p if c.tag.startswith("{" + SSV_NS)]
            if typed:
                try:
                    out[name] = (_value(typed[0]), typed[0].get("unit", ""), defined, source or "the inline set")
                except ValueError as exc:
                    raise ScenarioError(f"{where}: component '{component}', parameter '{name}': {exc}") from None
    return out


def _in_own_units(params: dict, fmu: Path, where: str, component: str) -> dict:
    """The parameter values in the units of the FMU's variables: a value given in another
    unit is converted (by the units its set defines and the FMU's, else by the unit's name),
    or refused when it does not convert."""
    variables = model_info(fmu)[2]
    out = {}
    for name, (value, unit, defined, source) in params.items():
        v = variables.get(name)
        if unit and v is not None and isinstance(value, float) and unit != v.unit:
            w = f"{where}: component '{component}', parameter '{name}' (in {source})"
            fmu_units = unit_definitions(fmu)
            if unit in defined and v.unit in fmu_units:
                factor, offset, _ = unit_conversion(unit, v.unit, defined, fmu_units, w)
            else:
                factor, offset = value_factor(unit, v.unit, w), 0.0
            value = factor * value + offset
        out[name] = value
    return out


def load_ssp(path: str | Path, unpack_dir: str | Path | None = None) -> Scenario:
    """A scenario from an SSP archive; its FMUs are unpacked into ``unpack_dir`` (default: a
    new temporary folder). Every error names the archive and what is wrong in it."""
    p = Path(path)
    where = f"SSP archive '{p.name}'"
    if not p.is_file():
        raise ScenarioError(f"SSP archive '{p}' does not exist")
    try:
        z = zipfile.ZipFile(p)
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
        raise ScenarioError(f"{where} is not a zip archive that can be read ({exc})".splitlines()[0]) from None
    with z:
        try:
            root = _xml(z, "SystemStructure.ssd", where)
        except KeyError:
            raise ScenarioError(f"{where} has no SystemStructure.ssd") from None
        system = root.find(_q(SSD_NS, "System"))
        if system is None:
            raise ScenarioError(f"{where}: SystemStructure.ssd has no System")
        if unpack_dir is None:  # removed when the process ends
            target = Path(tempfile.mkdtemp(prefix="pcosim_ssp_"))
            atexit.register(shutil.rmtree, target, True)
        else:
            target = Path(unpack_dir)
        instances, connectors = [], {}
        for k, comp in enumerate(system.iter(_q(SSD_NS, "Component")), 1):
            name, source = comp.get("name"), comp.get("source", "")
            if not name:
                raise ScenarioError(f"{where}: component {k} (source '{source}') has no name")
            if name in connectors:
                raise ScenarioError(f"{where}: two components are named '{name}'; each needs a name of its own")
            if comp.get("type", _FMU_TYPE) != _FMU_TYPE:
                raise ScenarioError(f"{where}: component '{name}' is of type '{comp.get('type')}', not an FMU")
            params = _parameters(comp, z, where, name)
            fmu = _extract(z, source, target, where, name)
            connectors[name] = {c.get("name") for c in comp.iter(_q(SSD_NS, "Connector"))}
            instances.append({"name": name, "fmu": str(fmu), "parameters": _in_own_units(params, fmu, where, name)})
    conns = []
    for c in system.iter(_q(SSD_NS, "Connection")):
        ends = [(c.get("startElement"), c.get("startConnector")), (c.get("endElement"), c.get("endConnector"))]
        for element, connector in ends:
            if element not in connectors:
                raise ScenarioError(f"{where}: a connection names the element '{element}'; its components are "
                                    f"{sorted(connectors)}")
            if connectors[element] and connector not in connectors[element]:
                raise ScenarioError(f"{where}: a connection names the connector '{element}.{connector}', which "
                                    f"'{element}' does not declare; its connectors are {sorted(connectors[element])}")
        entry = {"source": f"{ends[0][0]}.{ends[0][1]}", "target": f"{ends[1][0]}.{ends[1][1]}"}
        lt = c.find(_q(SSC_NS, "LinearTransformation"))
        if lt is not None:
            what = f"the linear transformation of the connection {entry['source']} -> {entry['target']}"
            entry["factor"] = _number(lt, "factor", 1.0, where, what)
            entry["offset"] = _number(lt, "offset", 0.0, where, what)
        conns.append(entry)
    data: dict = {"instances": instances, "connections": conns}
    extra = None
    for a in root.iter(_q(SSC_NS, "Annotation")):
        body = a.find(_q(PCOSIM_NS, "Scenario"))
        if a.get("type") == ANNOTATION and body is not None:
            try:
                extra = json.loads(body.text or "")
            except ValueError:
                raise ScenarioError(f"{where}: its {ANNOTATION} annotation is not JSON") from None
            if not isinstance(extra, dict):
                raise ScenarioError(f"{where}: its {ANNOTATION} annotation is not a JSON object")
    if extra:
        data.update({k: extra[k] for k in ("title", "run", "evaluation", "pantographs", "record") if k in extra})
    else:
        data["title"] = root.get("name", p.stem)
        de = root.find(_q(SSD_NS, "DefaultExperiment"))
        if de is not None and de.get("stopTime"):
            data["run"] = {"stop_time": _number(de, "stopTime", None, where, "its DefaultExperiment")}
    sc = parse_scenario(data, base_dir=target, where=where)
    if not extra:  # what the run's summary and console say of it
        sc = replace(sc, notes=sc.notes + (f"{where} has no {ANNOTATION} annotation: run and evaluation settings "
                                           "are pcosim's defaults (the evaluation window included)",))
    return sc


def load_system(path: str | Path) -> Scenario:
    """A scenario file (TOML), a shipped scenario by name or an SSP archive (``.ssp``, by its suffix)."""
    from .shipped import resolve
    path = resolve(path, "scenario", error=ScenarioError)
    return load_ssp(path) if path.suffix.lower() == ".ssp" else load_scenario(path)

