"""The table of hostile inputs to the ``pcosim`` command line (run by :mod:`tests.apps.hostile`).

Each :class:`Case` names its family, the command line, the files it needs, and the line the
user must see: a one-line error with exit status 2, or a warning on a run that completes.
"""
from __future__ import annotations

import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from orchestrator.shipped import SCENARIO_DIR
from tests.helpers import REPO_ROOT



SINGLE = (SCENARIO_DIR / "asm2_single.toml").read_text()
FE_SINGLE = (SCENARIO_DIR / "fe_single.toml").read_text()
SEED_DESIGN = (REPO_ROOT / "catenary_model" / "fe" / "designs" / "seed.toml").read_text()
FAMILIES = ("cli", "scenario", "design", "profile", "fmu-file", "set", "study", "ssp", "native")
TIMEOUT = 120  # [s] per case: the slowest case sets up an FMU and refuses within seconds


@dataclass(frozen=True)
class Case:
    family: str
    name: str
    argv: tuple  # '{S}' the scenario file, '{out}' the output folder, '{fmus}' the FMU folder, '{tmp}'
    expect: str  # a substring of the one line printed
    files: dict = field(default_factory=dict)  # name -> text, bytes or a function of the path
    code: int = 2
    warning: bool = False  # a documented warning on a run that completes


def _sc(old: str, new: str) -> str:
    assert old in SINGLE, old
    return SINGLE.replace(old, new)


def _design(old: str, new: str) -> str:
    assert old in SEED_DESIGN, old
    return SEED_DESIGN.replace(old, new)


RUN = ("run", "{S}", "--out", "{out}", "--build-dir", "{fmus}", "--no-progress")


def scenario(name: str, text: str, expect: str) -> Case:
    return Case("scenario", name, RUN, expect, {"S": text})


def run_set(name: str, item: str, expect: str, text: str = SINGLE) -> Case:
    return Case("set", name, RUN + ("--set", item), expect, {"S": text})


def _fmu_zip(kind: str):
    def make(path: Path, fmu_dir: Path):
        if kind == "not a zip":
            path.write_text("hello")
        elif kind == "empty":
            path.write_bytes(b"")
        elif kind == "truncated":  # a zip cut in the middle (its central directory lost)
            with zipfile.ZipFile(path, "w") as z:
                z.writestr("modelDescription.xml", "<fmiModelDescription/>")
                z.writestr("binaries/linux64/x.so", bytes(range(256)) * 400)
            path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
        else:
            with zipfile.ZipFile(path, "w") as z:
                if kind == "no model description":
                    z.writestr("readme.txt", "x")
                elif kind == "bad xml":
                    z.writestr("modelDescription.xml", "<fmiModelDescription")
                elif kind in ("model exchange only", "invalid"):
                    variables = "" if kind == "invalid" else (
                        '<ScalarVariable name="x" valueReference="0" causality="output" variability="continuous">'
                        "<Real/></ScalarVariable>")
                    z.writestr("modelDescription.xml", (
                        '<?xml version="1.0"?><fmiModelDescription fmiVersion="2.0" modelName="m" '
                        f'guid="{{0}}"><ModelExchange modelIdentifier="m"/><ModelVariables>{variables}'
                        "</ModelVariables><ModelStructure><Outputs><Unknown index=\"1\"/></Outputs>"
                        "</ModelStructure></fmiModelDescription>"))
                elif kind == "no binary":  # the real pantograph FMU without its binaries
                    with zipfile.ZipFile(fmu_dir / "Pantograph3Mass.fmu") as src:
                        for item in src.infolist():
                            if not item.filename.startswith("binaries/"):
                                z.writestr(item, src.read(item))
    return make


def fmu_file(name: str, kind: str, expect: str) -> Case:
    return Case("fmu-file", name, RUN, expect,
                {"x.fmu": _fmu_zip(kind), "S": _sc('fmu = "Pantograph3Mass"', 'fmu = "x.fmu"')})


def _profile_scenario(file: str = "z0.txt") -> str:
    return _sc('z0_harmonics = "1:0.4:20,2:0.6:-40,3:0.3:75,7:3.0:0,8:2.5:110,14:0.5:-60,15:0.4:30"',
               f'z0_file = "{file}"')


def profile(name: str, content, expect: str, via: str = "run") -> Case:
    if via == "run":
        return Case("profile", name, RUN, expect, {"z0.txt": content, "S": _profile_scenario("{tmp}/z0.txt")})
    return Case("profile", name, ("analytic", "steady", "--speed-kmh", "300", "--profile", "{tmp}/z0.txt"),
                expect, {"z0.txt": content})


def _uniform(n: int, z=lambda i: 5.3, span: float = 65.0) -> str:
    return f"# span_length_m = {span}\n" + "".join(f"{span * i / n:.9f} {z(i)!r}\n" for i in range(n))


STUDY = ("study", "{tmp}/study.toml", "--out", "{out}", "--build-dir", "{fmus}", "--no-progress")


def _vary(name: str, spec: str, unit: str = "") -> str:
    return f'[[vary]]\nname = "{name}"\n{spec}\n' + (f'unit = "{unit}"\n' if unit else "")


_GRID = "".join(_vary(n, "range = { start = 1, stop = 100, step = 1 }") for n in ("catenary.T", "catenary.k",
                                                                                 "pantograph.F_static"))


def study(name: str, text: str, expect: str) -> Case:
    """A study of asm2_single (its base next to it): refused before any case runs."""
    return Case("study", name, STUDY, expect, {"base.toml": SINGLE, "study.toml": 'base = "base.toml"\n' + text})


def design(name: str, text: str, expect: str) -> Case:
    return Case("design", name, ("fe", "static", "--design", "{tmp}/d.toml", "--out", "{out}"), expect,
                {"d.toml": text})


_GOOD_SSP: dict = {}  # FMU folder -> the members of asm2_single exported with its FMUs


def _ssp_members(fmu_dir: Path) -> dict:
    if str(fmu_dir) not in _GOOD_SSP:
        import tempfile

        from orchestrator.build import resolve_fmus
        from orchestrator.scenario import load_scenario
        from orchestrator.ssp import export_ssp
        sc = load_scenario(SCENARIO_DIR / "asm2_single.toml")
        with tempfile.TemporaryDirectory() as d:
            with zipfile.ZipFile(export_ssp(sc, Path(d) / "g.ssp", paths=resolve_fmus(sc, fmu_dir))) as z:
                _GOOD_SSP[str(fmu_dir)] = {n: z.read(n) for n in z.namelist()}
    return dict(_GOOD_SSP[str(fmu_dir)])


def _archive(edit=None, member="SystemStructure.ssd", field=None):
    """A writer of asm2_single's archive with ``member``'s text edited, or (``field``: offset,
    value) a 2-byte field of its central directory entry set (8: flags, 10: method)."""
    def write(path: Path, fmu_dir: Path):
        files = _ssp_members(fmu_dir)
        if edit is not None:
            files[member] = edit(files[member].decode()).encode()
        with zipfile.ZipFile(path, "w") as z:
            for n, data in files.items():
                z.writestr(n, data)
        if field is not None:
            data = bytearray(path.read_bytes())
            at = data.rfind(member.encode()) - 46 + field[0]
            data[at:at + 2] = field[1].to_bytes(2, "little")
            path.write_bytes(data)
    return write


def ssp(name: str, writer, expect: str) -> Case:
    return Case("ssp", name, ("run", "{tmp}/a.ssp", "--out", "{out}", "--no-progress"), expect, {"a.ssp": writer})


def native(name: str, sets: tuple, expect: str) -> Case:
    argv = ("build", "--native", "--fmu", "CatenaryASM2") + sum((("--set", f"CatenaryASM2.{x}") for x in sets), ())
    return Case("native", name, argv + ("--dir", "{out}"), expect)


_NO_ANNOTATION = lambda s: re.sub(r"\s*<ssd:Annotations>.*</ssd:Annotations>", "", s, flags=re.S)  # noqa: E731

CASES: list[Case] = [
    # -- SSP archives from other tools -------------------------------------------------------------
    ssp("a component without a name", _archive(lambda s: s.replace('<ssd:Component name="catenary" ', '<ssd:Component ')),
        "component 1 (source 'resources/catenary_CatenaryASM2.fmu') has no name"),
    ssp("two components of one name", _archive(lambda s: s.replace('name="pantograph" type', 'name="catenary" type')),
        "two components are named 'catenary'"),
    ssp("factor abc", _archive(lambda s: s.replace('endConnector="F_contact_1"/>', 'endConnector="F_contact_1">'
                                                   '<ssc:LinearTransformation factor="abc"/></ssd:Connection>')),
        "has factor='abc', which is not a number"),
    ssp("stopTime abc", _archive(lambda s: _NO_ANNOTATION(s).replace(
        "</ssd:System>", '</ssd:System><ssd:DefaultExperiment stopTime="abc"/>')), "has stopTime='abc'"),
    ssp("a truncated parameter set", _archive(lambda s: s[: len(s) // 2], "resources/pantograph.ssv"),
        "member 'resources/pantograph.ssv' is not valid XML"),
    ssp("an encrypted member", _archive(field=(8, 1)), "member 'SystemStructure.ssd' is encrypted"),
    ssp("a deflate64 member", _archive(member="resources/catenary_CatenaryASM2.fmu", field=(10, 9)),
        "is compressed by method 9 (e.g. 9 is deflate64)"),
    ssp("F_static in kg", _archive(lambda s: s.replace('unit="N"', 'unit="kg"'), "resources/pantograph.ssv"),
        "unit 'kg' (mass) does not convert to 'N' (force)"),
    ssp("an annotation that is a list", _archive(lambda s: re.sub(r"<pcosim:Scenario>.*</pcosim:Scenario>",
                                                                  "<pcosim:Scenario>[1, 2]</pcosim:Scenario>", s,
                                                                  flags=re.S)),
        "its org.pcosim.scenario annotation is not a JSON object"),
    # -- native export: parameters in their ranges before anything is fitted ---------------------
    native("tension 1e308", ("T=1e308",), "parameter 'T' must be at most 1e+06 N (got 1e+308)"),
    native("separation 1e300", ("n_pantographs=2", "L=1e300"), "parameter 'L' must be in (0, 10000] m"),
    native("offsets 1e300", ("n_pantographs=2", "offsets=1e300,0"), "'offsets' must be distances of at most 10000 m"),
    native("damping 1e9", ("alpha=1e9",), "parameter 'alpha' must be at most 1000 1/s (got 1e+09)"),
    native("density 1e9", ("mu=1e9",), "parameter 'mu' must be at most 1000 kg/m (got 1e+09)"),
    native("speed below 0", ("speed=-5",), "parameter 'speed' must be > 0 m/s (got -5)"),
    # -- study files: bounded in time and memory (counted before any case is made) ---------------
    study("range step of the smallest double", _vary("catenary.speed", "range = { start = 250, stop = 300, step = 5e-324 }",
                                                     "km/h"),
          "has more than 1e308 values: at most 100000"),
    study("a grid of 1e8 cases", _GRID + _vary("pantograph.k_h", "range = { start = 1, stop = 100, step = 1 }"),
          "100000000 cases (100 catenary.T x 100 catenary.k x 100 pantograph.F_static x 100 pantograph.k_h): "
          "at most 100000"),
    study("a tower of powers", '[derived]\n"catenary.F_mean" = "10**10**10"\n',
          "[derived] 'catenary.F_mean': '10**10**10' overflows for {}: a value must be finite"),
    study("a sum of 5001 terms", '[derived]\n"catenary.F_mean" = "' + "+".join(["1"] * 5001) + '"\n',
          "the expression has 10001 characters: at most 500"),
    study("2**2**2**2**2", '[derived]\n"catenary.F_mean" = "2**2**2**2**2"\n', "overflows for {}"),
    study("a grid of 1e7 cases", _GRID + '[random]\nn = 10\n[[random.parameters]]\nname = "pantograph.k_h"\n'
          'distribution = "uniform"\nlow = 40000.0\nhigh = 60000.0\n',
          "10000000 cases (100 catenary.T x 100 catenary.k x 100 pantograph.F_static x 10 random): at most 100000"),
    study("nested parentheses", '[derived]\n"catenary.F_mean" = "' + "(" * 240 + "1" + ")" * 240 + '"\n',
          "is not an expression"),
    study("a derived infinity", '[derived]\n"catenary.F_mean" = "1e308 * 10"\n', "is inf for {}: a value must be finite"),
    # -- the command line itself ----------------------------------------------------------
    Case("cli", "no command", (), "the following arguments are required: COMMAND"),
    Case("cli", "unknown command", ("frobnicate",), "invalid choice: 'frobnicate'"),
    Case("cli", "run without scenario", ("run",), "the following arguments are required: scenario, --out"),
    Case("cli", "run without --out", ("run", "{S}"), "the following arguments are required: --out",
         {"S": SINGLE}),
    Case("cli", "step not a number", RUN + ("--step", "abc"), "argument --step: invalid float value: 'abc'",
         {"S": SINGLE}),
    Case("cli", "empty --out", ("run", "{S}", "--out", ""), "--out: must name a folder or file (got '')", {"S": SINGLE}),
    Case("cli", "blank --out", ("study", "{S}", "--out", "  "), "--out: must name a folder or file (got '  ", {"S": SINGLE}),
    Case("cli", "a model identifier of 5000 characters", ("build", "--native", "--pantograph", "{tmp}/p.toml",
                                                           "--name", "x" * 5000, "--dir", "{tmp}/native"),
         "(5000 characters) must be a C identifier (letters, digits, '_') of at most 64 characters",
         {"p.toml": '[pantograph]\nm = [6.6, 5.8, 5.8]\nc = [0.0, 0.0, 70.0]\nk = [7000.0, 14100.0, 80.0]\n'}),
    Case("cli", "step negative", RUN + ("--step", "-1"), "[run] step must be in (0, stop_time] s (got -1.0)",
         {"S": SINGLE}),
    Case("cli", "step nan", RUN + ("--step", "nan"), "[run] step must be in (0, stop_time] s (got nan)",
         {"S": SINGLE}),
    Case("cli", "stop-time inf", RUN + ("--stop-time", "inf"), "[run] stop_time must be in (0, 86400] s (got inf)",
         {"S": SINGLE}),
    Case("cli", "stop-time 0", RUN + ("--stop-time", "0"), "[run] stop_time must be in (0, 86400] s (got 0.0)",
         {"S": SINGLE}),
    Case("cli", "stop-time not whole steps", RUN + ("--stop-time", "0.01"),
         "[run] stop_time (0.01 s) must be a whole number of steps (0.004 s)", {"S": SINGLE}),
    Case("cli", "call-timeout 0", RUN + ("--call-timeout", "0"),
         "[run] call_timeout must be in [0.01, 86400] s (got 0.0)", {"S": SINGLE}),
    Case("cli", "call-timeout nan", RUN + ("--call-timeout", "nan"),
         "[run] call_timeout must be in [0.01, 86400] s (got nan)", {"S": SINGLE}),
    Case("cli", "unknown algorithm", RUN + ("--algorithm", "euler"), "argument --algorithm: invalid choice: 'euler'",
         {"S": SINGLE}),
    Case("cli", "--out is a file", ("run", "{S}", "--out", "{tmp}/afile", "--build-dir", "{fmus}"),
         "--out '{tmp}/afile' exists and is not a folder", {"S": SINGLE, "afile": "x"}),
    Case("cli", "--out under a file", ("run", "{S}", "--out", "{tmp}/afile/out", "--build-dir", "{fmus}"),
         "--out '{tmp}/afile/out' cannot be created: '{tmp}/afile' is a file", {"S": SINGLE, "afile": "x"}),
    Case("cli", "export under a file", ("export", "{S}", "--out", "{tmp}/afile/x.ssp", "--build-dir", "{fmus}"),
         "the folder of --out '{tmp}/afile' cannot be created: '{tmp}/afile' is a file", {"S": SINGLE, "afile": "x"}),
    Case("cli", "build under a file", ("build", "--dir", "{tmp}/afile/x"),
         "the FMU folder '{tmp}/afile/x' cannot be created", {"afile": "x"}),
    Case("cli", "set without =", RUN + ("--set", "catenary.speed"),
         "--set must be instance.parameter=value (got 'catenary.speed')", {"S": SINGLE}),
    Case("cli", "set without instance", RUN + ("--set", "speed=3"),
         "--set must be instance.parameter=value (got 'speed=3')", {"S": SINGLE}),
    Case("cli", "receptance speed negative", ("analytic", "receptance", "--speed-kmh", "-5", "--freq-hz", "1"),
         "--speed-kmh must be in [0, 2000] km/h (got -5)"),
    Case("cli", "receptance frequency nan", ("analytic", "receptance", "--speed-kmh", "300", "--freq-hz", "nan"),
         "--freq-hz"),
    Case("cli", "receptance separation negative",
         ("analytic", "receptance", "--speed-kmh", "300", "--freq-hz", "1", "--separation-m", "-1"),
         "--separation-m"),
    Case("cli", "steady speed 0", ("analytic", "steady", "--speed-kmh", "0"), "--speed-kmh"),
    Case("cli", "steady three pantographs, no spacing", ("analytic", "steady", "--speed-kmh", "300", "--harmonic",
                                                          "7:3", "--pantographs", "3"),
         "--separation-m or --offsets is required with --pantographs 3 (valid: > 0 m)"),
    Case("cli", "steady offsets increasing", ("analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3",
                                              "--offsets", "0", "40", "80"),
         "--offsets must end with 0, the trailing pantograph's own offset (got [0.0, 40.0, 80.0])"),
    Case("cli", "steady fmax 0", ("analytic", "steady", "--speed-kmh", "300", "--fmax-hz", "0"), "--fmax-hz"),
    Case("cli", "steady mean force negative", ("analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3",
                                               "--mean-force", "-1"),
         "--mean-force"),
    Case("cli", "steady bad harmonic", ("analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:x"),
         "must be N:AMPLITUDE_MM[:PHASE_DEG]"),
    Case("cli", "steady harmonic 0", ("analytic", "steady", "--speed-kmh", "300", "--harmonic", "0:3"),
         "number must be in 1..20000 (got 0)"),
    Case("cli", "steady harmonic 2 m", ("analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:2000"),
         "amplitude must be finite and at most 1000 mm"),
    Case("cli", "steady pantograph file missing",
         ("analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3", "--pantograph", "{tmp}/nope.toml"),
         "nope.toml"),
    Case("cli", "fe mesh 0", ("fe", "static", "--out", "{out}", "--mesh-size", "0"), "--mesh-size"),
    Case("cli", "fe mesh 100 m", ("fe", "static", "--out", "{out}", "--mesh-size", "100"), "--mesh-size"),
    Case("cli", "fe unknown design", ("fe", "static", "--out", "{out}", "--design", "nowhere"), "nowhere"),
    Case("cli", "paper jobs 0", ("paper", "--out", "{out}", "--jobs", "0"), "--jobs"),
    Case("cli", "paper unknown part", ("paper", "--out", "{out}", "--parts", "foo"), "foo"),

    # -- scenario files -------------------------------------------------------------------
    scenario("stop_time inf", _sc("stop_time = 20.0 ", "stop_time = inf "),
             "[run] stop_time must be in (0, 86400] s (got inf)"),
    scenario("stop_time 1e12", _sc("stop_time = 20.0 ", "stop_time = 1e12 "), "[run] stop_time must be in (0, 86400] s"),
    scenario("stop_time text", _sc("stop_time = 20.0 ", 'stop_time = "20" '),
             "[run] stop_time must be in (0, 86400] s (got '20')"),
    scenario("step nan", _sc("step = 0.004 ", "step = nan "), "[run] step must be in (0, stop_time] s (got nan)"),
    scenario("tolerance 0", _sc("tolerance = 1e-9", "tolerance = 0"), "[run] tolerance must be in (0, 1) (got 0)"),
    scenario("tolerance nan", _sc("tolerance = 1e-9", "tolerance = nan"), "[run] tolerance must be in (0, 1) (got nan)"),
    scenario("max_iterations true", _sc("max_iterations = 20", "max_iterations = true"),
             "[run] max_iterations must be an integer >= 1 (got True)"),
    scenario("record_every 0", _sc("max_iterations = 20", "max_iterations = 20\nrecord_every = 0"),
             "[run] record_every must be an integer >= 1 (got 0)"),
    scenario("relaxation 2", _sc("max_iterations = 20", "max_iterations = 20\nrelaxation = 2.0"),
             "[run] relaxation must be in (0, 1.5] (got 2.0)"),
    scenario("algorithm unknown", _sc('algorithm = "iterative"', 'algorithm = "euler"'), "[run] algorithm must be one of"),
    scenario("order incomplete", _sc("max_iterations = 20", 'max_iterations = 20\norder = ["catenary"]'),
             "[run] order must list every instance once"),
    scenario("force_limit 0", _sc("max_iterations = 20", "max_iterations = 20\nforce_limit = 0"),
             "[run] force_limit must be a number > 0 N (got 0)"),
    scenario("height_limit nan", _sc("max_iterations = 20", "max_iterations = 20\nheight_limit = nan"),
             "[run] height_limit must be a number > 0 m (got nan)"),
    scenario("setup_timeout huge", _sc("max_iterations = 20", "max_iterations = 20\nsetup_timeout = 1e9"),
             "[run] setup_timeout must be in [0.01, 86400] s (got 1000000000.0)"),
    scenario("unknown run key", _sc("[run]\n", "[run]\nstepsize = 2\n"), "unknown key(s) ['stepsize'] in 's.toml' [run]"),
    scenario("unknown top key", "colour = 'red'\n" + SINGLE, "unknown key(s) ['colour'] in 's.toml'"),
    scenario("run as array", _sc("[run]\n", "[[run]]\n"), "'run' must be a table [run] (got list)"),
    scenario("lowpass text", _sc("lowpass_hz = 20.0", 'lowpass_hz = "twenty"'),
             "[evaluation] lowpass_hz must be a finite number (got 'twenty')"),
    scenario("lowpass nan", _sc("lowpass_hz = 20.0", "lowpass_hz = nan"),
             "[evaluation] lowpass_hz must be a finite number (got nan)"),
    scenario("lowpass true", _sc("lowpass_hz = 20.0", "lowpass_hz = true"),
             "[evaluation] lowpass_hz must be a finite number (got True)"),
    scenario("lowpass 1e-6", _sc("lowpass_hz = 20.0", "lowpass_hz = 1e-6"),
             "[evaluation] lowpass_hz must be in [0.1, 10000] Hz (got 1e-06)"),
    scenario("evaluation start negative", _sc("start = 10.0 ", "start = -5.0 "),
             "[evaluation] start must be >= 0 s (got -5.0)"),
    scenario("evaluation end before start", _sc("start = 10.0 ", "start = 10.0\nend = 5.0\n"),
             "[evaluation] end must be after start (10.0 s) (got 5.0)"),
    scenario("span_length 1e-6 m", _sc("lowpass_hz = 20.0\nspan_length = 65.0 ", "lowpass_hz = 20.0\nspan_length = 1e-6 "),
             "[evaluation] span_length must be in [1, 1000] m, a catenary's span (got 1e-06)"),
    scenario("record not an array", _sc('title = "ASM2', 'record = "x"\ntitle = "ASM2'),
             "'record' must be an array (record = [...]) (got str)"),
    scenario("record unknown output", _sc('title = "ASM2', 'record = ["catenary.nope"]\ntitle = "ASM2'),
             "record: 'catenary.nope' is not an output of the scenario's instances; the outputs of 'catenary' are"),
    scenario("instance without fmu", _sc('fmu = "Pantograph3Mass"\n', ""), "[[instances]] #2 needs 'name' and 'fmu'"),
    scenario("duplicate instance names", _sc('name = "pantograph"\nfmu', 'name = "catenary"\nfmu'),
             "instance names must be unique (got ['catenary', 'catenary'])"),
    scenario("parameters not a table", _sc('fmu = "Pantograph3Mass"\n[instances.parameters]\nF_static = 157.3',
                                           'fmu = "Pantograph3Mass"\nparameters = 5'),
             "'parameters' must be a table (got 5)"),
    scenario("connection of one name", _sc('["catenary.z_wire_1", "pantograph.z_wire"],', '["catenary.z_wire_1"],'),
             "each connection is ['source.output', 'target.input']"),
    scenario("connection factor 0", _sc('["catenary.z_wire_1", "pantograph.z_wire"],',
                                        '{source = "catenary.z_wire_1", target = "pantograph.z_wire", factor = 0},'),
             "'factor' must not be 0"),
    scenario("connection factor nan", _sc('["catenary.z_wire_1", "pantograph.z_wire"],',
                                          '{source = "catenary.z_wire_1", target = "pantograph.z_wire", factor = nan},'),
             "'factor' must be a finite number (got nan)"),
    scenario("connection to no variable", _sc('"catenary.z_wire_1", "pantograph.z_wire"',
                                              '"catenary.z_wire_9", "pantograph.z_wire"'),
             "instance 'catenary' has no variable 'z_wire_9'; its outputs are"),
    scenario("connection to an output", _sc('"pantograph.F_contact", "catenary.F_contact_1"',
                                            '"pantograph.F_contact", "catenary.x_1"'),
             "'catenary.x_1' is output, not an input"),
    scenario("input connected twice", _sc('["catenary.z_wire_1", "pantograph.z_wire"],',
                                          '["catenary.z_wire_1", "pantograph.z_wire"],\n  '
                                          '["catenary.z_wire_2", "pantograph.z_wire"],'),
             "input pantograph.z_wire is connected twice"),
    scenario("units differ", _sc('"pantograph.F_contact", "catenary.F_contact_1"',
                                 '"pantograph.z_head", "catenary.F_contact_1"'), "units differ ('m' -> 'N')"),
    scenario("pantograph role without force", _sc('force = "pantograph.F_contact"\n', ""),
             "[[pantographs]] #1 needs 'force'"),
    scenario("no instances", 'title = "empty"\n', "declares no [[instances]]"),
    scenario("not TOML", "this is = = not toml\n", "s.toml"),
    scenario("binary garbage", b"\x00\xff\xfe\x89PNG\r\n", "s.toml"),
    scenario("nested too deeply", "a = " + "[" * 5000 + "]" * 5000 + "\n", "is nested too deeply to be read"),
    scenario("record too large", _sc("stop_time = 20.0 ", "stop_time = 86000.0 ").replace("step = 0.004 ", "step = 0.0001 "),
             "[run] the record of 860000001 samples of 3 variables and the time would take 25.6 GiB (limit 4 GiB): "
             "set record_every >= 7 or a shorter stop_time"),
    Case("scenario", "scenario missing", ("run", "{tmp}/nope.toml", "--out", "{out}"),
         "scenario file '{tmp}/nope.toml' does not exist"),
    Case("scenario", "scenario is a folder", ("run", "{tmp}", "--out", "{out}"), "{tmp}"),

    # -- FE designs ---------------------------------------------------------------------------
    design("unknown key", _design("presag = 0.0", "presag = 0.0\ncolour = 1"), "colour"),
    design("tension negative", _design("T = 31500.0", "T = -31500.0"), "T"),
    design("spans 0", _design("spans = 30", "spans = 0"), "spans"),
    design("spans 10000", _design("spans = 30", "spans = 10000"), "spans"),
    design("span length nan", _design("span_length = 65.0 ", "span_length = nan "), "span_length"),
    design("tension text", _design("T = 31500.0", 'T = "high"'), "T"),
    design("dropper outside the span", _design("positions = [6.0,", "positions = [-6.0,"),
           "[droppers]: dropper 1 at -6 m lies outside its span (0, 65) m"),
    design("not TOML", "spans = = 3\n", "d.toml"),
    Case("design", "design missing", ("fe", "static", "--design", "{tmp}/nope.toml", "--out", "{out}"), "nope.toml"),

    # -- height profiles -------------------------------------------------------------------
    profile("missing", None, "does not exist"),
    profile("three columns", "0 1 2\n", "expected two numbers 'x z', got 3"),
    profile("text line", "0 5.3\n1 5.3\nfoo bar\n", "line 3"),
    profile("nan height", "0 5.3\n1 nan\n2 5.3\n3 5.3\n", "samples must be finite numbers"),
    profile("three samples", "0 5.3\n1 5.4\n2 5.3\n", "needs at least 4 samples"),
    profile("not uniform", "0 5.3\n1 5.3\n3 5.3\n4 5.3\n5 5.3\n", "uniformly spaced"),
    profile("amplitude 1e300", _uniform(64, lambda i: 5.3 + (1e300 if i == 3 else 0.0)),
            "the mean height must be within 100 m of 0"),
    profile("a height 2 m from the mean", _uniform(64, lambda i: 5.3 + (2.0 if i == 3 else 0.0)),
            "every height must be within 1 m of the mean"),
    profile("too many samples", _uniform(70_000), "at most 65536 samples over the span (got 70000)"),
    profile("16 MiB file", b"# padding\n" * (1_700_000), "MiB: at most 16 MiB (65536 samples) are read"),
    profile("span negative", "# span_length_m = -65\n0 5.3\n1 5.3\n2 5.3\n3 5.3\n", "span"),
    profile("steady: missing", None, "does not exist", via="steady"),
    profile("steady: nan height", "0 5.3\n1 nan\n2 5.3\n3 5.3\n", "samples must be finite numbers", via="steady"),

    # -- FMU files --------------------------------------------------------------------------
    fmu_file("not a zip", "not a zip", "cannot be read: File is not a zip file"),
    fmu_file("empty file", "empty", "cannot be read"),
    fmu_file("truncated", "truncated", "cannot be read"),
    fmu_file("no model description", "no model description", "There is no item named 'modelDescription.xml'"),
    fmu_file("malformed XML", "bad xml", "cannot be read"),
    fmu_file("model exchange only", "model exchange only", "is not a co-simulation FMU"),
    fmu_file("invalid model description", "invalid", "its modelDescription.xml is not valid: ERROR (line 1"),
    fmu_file("no binary for this platform", "no binary", "could not be instantiated"),
    Case("fmu-file", "FMU missing", RUN, "FMU file", {"S": _sc('fmu = "Pantograph3Mass"', 'fmu = "nowhere/P.fmu"')}),

    # -- parameters with --set ---------------------------------------------------------------
    run_set("no such instance", "train.speed=3", "--set train.speed: no instance 'train'"),
    run_set("no such parameter", "catenary.sped=3", "instance 'catenary': no parameter 'sped'; its parameters are"),
    run_set("an output", "catenary.z_wire_1=3", "instance 'catenary': no parameter 'z_wire_1'"),
    run_set("x_start nan", "catenary.x_start=nan", "parameter 'x_start' must be a finite number (got nan)"),
    run_set("n_pantographs true", "catenary.n_pantographs=true", "parameter 'n_pantographs' must be an Integer (got True)"),
    run_set("n_pantographs 9", "catenary.n_pantographs=9", "parameter 'n_pantographs' must be in [1, 8] (got 9)"),
    run_set("n_pantographs 2.5", "catenary.n_pantographs=2.5", "parameter 'n_pantographs' must be an Integer (got 2.5)"),
    run_set("F_static negative", "pantograph.F_static=-157", "parameter 'F_static' must be in [0, 10000] N (got -157)"),
    run_set("F_static text", "pantograph.F_static=lots", "parameter 'F_static' must be a Real (got 'lots')"),
    run_set("F_mean nan", "catenary.F_mean=nan", "F_mean"),
    run_set("F_mean negative", "catenary.F_mean=-3", "parameter 'F_mean' must be in [0, 10000] N (got -3)"),
    run_set("speed negative", "catenary.speed=-5", "parameter 'speed' must be > 0 m/s (got -5)"),
    run_set("speed above the wave speed", "catenary.speed=1e9", "must be below the wave speed"),
    run_set("span_length 0", "catenary.span_length=0", "span_length"),
    run_set("k_h inf", "pantograph.k_h=inf", "k_h"),
    run_set("k_h 0", "pantograph.k_h=0", "parameter 'k_h' must be > 0 (got 0)"),
    run_set("mass 0", "pantograph.m[1]=0", "parameter 'm[1]' must be > 0 (got 0)"),
    run_set("fit_tolerance 0", "catenary.fit_tolerance=0", "parameter 'fit_tolerance' must be in [1e-06, 0.1] (got 0)"),
    run_set("fit_tolerance nan", "catenary.fit_tolerance=nan", "fit_tolerance"),
    run_set("harmonics garbage", "catenary.z0_harmonics=lots", "parameter 'z0_harmonics'"),
    run_set("harmonic amplitude 1e300", "catenary.z0_harmonics=7:1e300", "amplitude must be finite and at most 1000 mm"),
    run_set("z0_file missing", "catenary.z0_file=/nowhere/z0.txt", "height profile '/nowhere/z0.txt' does not exist"),
    run_set("input_interpolation 7", "pantograph.input_interpolation=7", "input_interpolation"),
    run_set("FE speed above the wave speed", "catenary.speed=160",
            "instance 'catenary': parameter 'speed' must be in [0, 151.4) m/s, below the contact wire's wave speed",
            FE_SINGLE),
    Case("set", "FE design of 10000 spans", RUN + ("--set", "catenary.design={tmp}/d.toml"),
         "'spans' must be an integer in [1, 1000] (got 10000)",
         {"S": FE_SINGLE, "d.toml": _design("spans = 30", "spans = 10000")}),
    run_set("FE mesh size 0", "catenary.mesh_size=0", "mesh_size", FE_SINGLE),

    # -- legal but unusual: run, with a warning -----------------------------------------------
    Case("scenario", "self-loop (warning)", RUN + ("--stop-time", "0.2", "--algorithm", "jacobi"),
         "pcosim: warning: connection pantograph.z_head -> pantograph.z_wire feeds an output of 'pantograph' "
         "back to its own input",
         {"S": _sc('''connections = [
  ["pantograph.F_contact", "catenary.F_contact_1"],
  ["catenary.z_wire_1", "pantograph.z_wire"],
]''', 'connections = [["pantograph.z_head", "pantograph.z_wire"], ["pantograph.F_contact", "catenary.F_contact_1"]]')},
         code=0, warning=True),
    Case("set", "FE speed above 70 % of the wave speed (warning)", RUN + ("--stop-time", "0.05", "--set",
                                                                          "catenary.speed=120"),
         "pcosim: warning: instance 'catenary': speed 120 m/s is 0.79 of the contact wire's wave speed (151.4 m/s); "
         "EN 50119 recommends at most 0.7 of it", {"S": FE_SINGLE}, code=0, warning=True),
    Case("scenario", "pantograph unconnected (warning)", RUN + ("--stop-time", "0.2"),
         "pcosim: warning: instance 'pantograph': none of its inputs ['z_wire'] is connected",
         {"S": _sc('  ["catenary.z_wire_1", "pantograph.z_wire"],\n', "")}, code=0, warning=True),
]
