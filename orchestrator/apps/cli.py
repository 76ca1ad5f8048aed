"""The ``pcosim`` command line.

The parser and the dispatch to the applications:

    pcosim demo [--out DIR]                    the main job: the ASM2 single-pantograph scenario
    pcosim build [--force] [--dir DIR]         build the FMUs (only those whose sources changed)
    pcosim run SCENARIO --out DIR              run a co-simulation scenario (a shipped name, a TOML
                                               file or an .ssp archive)
    pcosim check RUN_DIR                       a finished ASM2 run against the closed form
    pcosim export SCENARIO.toml --out X.ssp    the scenario as an SSP 1.0 archive with its FMUs
    pcosim study STUDY --out DIR               a sweep or Monte Carlo study (local processes or Dask)
    pcosim list                                the shipped scenarios, studies and FE designs
    pcosim cache [--clear]                     where the built FMUs are cached; empty the cache
    pcosim analytic receptance ...             poles and receptances of ASM2 (JSON)
    pcosim analytic steady ...                 steady contact forces and sigma (Eqs. 24-30, 45)
    pcosim analytic demo [--out DIR]           the paper's Figs. 4, 9, 17 and a JSON summary
    pcosim fe static --design D --out DIR      initial configuration and k_z of a catenary design
    pcosim paper --out DIR                     the seed paper's FE figures beside ASM2

Bad input (any :class:`~pcosim_base.InputError`) ends with a one-line message
naming the parameter, its value and the valid range, and exit status 2; any other error is
a bug: its traceback is printed and the exit status is 1.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
import traceback

import numpy as np

from catenary_model.analytic import SEED_ASM2
from catenary_model.analytic.profile import DEFAULT_SPAN_LENGTH
from catenary_model.fe import DEFAULT_MESH_SIZE, MESH_SIZE_RANGE, PRESETS
from pcosim_base import InputError

from ..algorithms import ALGORITHMS

__all__ = ["main", "build_parser", "process_age"]


def process_age() -> float:
    """Seconds since this process started (from ``/proc`` where there is one; else 0, and
    the whole run is counted from here)."""
    try:
        with open("/proc/self/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])
        return max(0.0, uptime - int(fields[19]) / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError, AttributeError):
        return 0.0


#: When the command began (``time.perf_counter``): the process's start, as near as known.
STARTED = time.perf_counter() - process_age()


def folder_path(text: str) -> str:
    """An ``--out`` value: a folder's path, not empty (an empty one would be the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"must name a folder or file (got {text!r})")
    return text


def _string_options(p: argparse.ArgumentParser) -> None:
    """The ASM2 string's parameters as options, defaulting to the paper's fitted values."""
    d = SEED_ASM2
    g = p.add_argument_group("ASM2 string (defaults: the paper's fitted values)")
    g.add_argument("--tension", type=float, default=d.T, metavar="N", help=f"T [N] (default {d.T:g})")
    g.add_argument("--support-stiffness", type=float, default=d.k, metavar="N_per_m2",
                   help=f"k [N/m^2] (default {d.k:g})")
    g.add_argument("--density", type=float, default=d.mu, metavar="KG_PER_M",
                   help=f"mu [kg/m] (default {d.mu:g})")
    g.add_argument("--alpha", type=float, default=d.alpha, metavar="A",
                   help=f"Rayleigh alpha [1/s] (default {d.alpha:g})")
    g.add_argument("--beta", type=float, default=d.beta, metavar="B",
                   help=f"Rayleigh beta [s] (default {d.beta:g})")


def _system_options(p: argparse.ArgumentParser) -> None:
    """The options that change a scenario's system: parameters, step, stop time, FMU folder."""
    p.add_argument("--set", action="append", metavar="INSTANCE.PARAM=VALUE", help="override a parameter (repeatable)")
    p.add_argument("--step", type=float, default=None, help="communication step [s]")
    p.add_argument("--stop-time", type=float, default=None, help="simulated time [s]")
    p.add_argument("--call-timeout", type=float, default=None, metavar="S",
                   help="the longest the FMU calls of one step (or of the set-up) may take [s] "
                        "(default: the scenario's, else 600)")
    p.add_argument("--build-dir", default=None, help="where the built FMUs are (default: the cache, see "
                                                     "'pcosim cache')")


def _app(module: str, name: str):
    """The function ``name`` of the application module ``module``, imported when first called
    (a command loads only what it needs)."""
    def call(*args):
        return getattr(importlib.import_module(f"{__package__}.{module}"), name)(*args)
    call.__name__ = name
    return call


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (with where to look for help) and exit status 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    lo, hi = MESH_SIZE_RANGE
    parser = _Parser(prog="pcosim", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = sub.add_parser("demo", help="the main job: build the FMUs and co-simulate the ASM2 "
                                       "single-pantograph scenario at 300 km/h")
    demo.add_argument("--out", type=folder_path, default="results/demo", help="output folder (default results/demo)")
    demo.add_argument("--no-progress", action="store_true", help="no progress bar")
    demo.set_defaults(func=_app("cosim", "cmd_demo"))

    build = sub.add_parser("build", help="build the FMUs with pythonfmu (only what changed), or with --native "
                                         "export C source FMUs that need no Python")
    build.add_argument("--dir", default=None, help="output folder (default: the cache, see 'pcosim cache')")
    build.add_argument("--force", action="store_true", help="rebuild even if up to date")
    build.add_argument("--native", action="store_true",
                       help="FMI 2.0 source FMUs in C with a binary for this platform: CatenaryASM2 (the receptances "
                            "fitted now, for the parameters given), Pantograph3Mass, Pantograph2Mass")
    build.add_argument("--fmu", action="append", metavar="NAME", help="with --native: which (repeatable; default all)")
    build.add_argument("--set", action="append", metavar="FMU.PARAM=VALUE",
                       help="with --native: a parameter of an FMU, e.g. CatenaryASM2.speed=69.44 (repeatable)")
    build.add_argument("--scenario", default=None,
                       help="with --native: export the FMUs a scenario uses, with its instances' parameters")
    build.add_argument("--pantograph", default=None, metavar="TOML",
                       help="with --native: also a lumped pantograph from a TOML file's [pantograph] table")
    build.add_argument("--name", default=None, help="with --pantograph: its model identifier (default: the file's stem)")
    build.add_argument("--sources-only", action="store_true", help="with --native: no binary, sources only")
    build.set_defaults(func=_app("cosim", "cmd_build"))

    run = sub.add_parser("run", help="run a co-simulation scenario (a shipped name, a TOML file) or an SSP archive")
    run.add_argument("scenario", help="a shipped scenario (see 'pcosim list'), e.g. asm2_single, a scenario "
                                      "file or an .ssp archive; a file that exists wins")
    run.add_argument("--out", type=folder_path, required=True, help="output folder for results, summary and plots")
    _system_options(run)
    run.add_argument("--algorithm", choices=ALGORITHMS, default=None)
    run.add_argument("--no-error-estimate", action="store_true",
                     help="no error estimate in the summary (it repeats the run at 2 and 4 times the step: "
                          "+75 %% of the run's time)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument("--native", action="store_true", help="swap in the native FMUs (C, exported for the scenario's "
                                                          "parameters) for CatenaryASM2 and the pantographs")
    run.set_defaults(func=_app("cosim", "cmd_run"))

    chk = sub.add_parser("check", help="a finished ASM2 run against the closed form: each contact-force "
                                       "harmonic, sigma both ways, the start-up ring")
    chk.add_argument("run_dir", metavar="RUN_DIR", help="the output folder of a run (holding summary.json)")
    chk.add_argument("--json", action="store_true", help="print the summary's closed_form block as JSON")
    chk.set_defaults(func=_app("check", "cmd_check"))

    exp = sub.add_parser("export", help="write a scenario as an SSP 1.0 archive with its FMUs, for other masters")
    exp.add_argument("scenario", help="a shipped scenario, a scenario file (TOML) or an SSP archive")
    exp.add_argument("--out", type=folder_path, required=True, help="the .ssp file to write")
    _system_options(exp)
    exp.add_argument("--native", action="store_true", help="with the native FMUs (C) for CatenaryASM2 and the pantographs")
    exp.set_defaults(func=_app("cosim", "cmd_export"))

    stu = sub.add_parser("study", help="a parameter sweep or Monte Carlo study of a scenario (a shipped name, "
                                       "a study TOML)")
    stu.add_argument("study", help="a shipped study (see 'pcosim list'), e.g. asm2_speed_sweep, or a study "
                                   "file; a file that exists wins")
    stu.add_argument("--out", type=folder_path, required=True,
                     help="output folder: cases/, cases.csv, study.json, plots")
    _worker_options(stu, 1)
    stu.add_argument("--force", action="store_true", help="rerun the cases already done")
    stu.add_argument("--build-dir", default=None, help="where the built FMUs are (default: the cache)")
    stu.add_argument("--no-progress", action="store_true", help="no progress bar")
    stu.set_defaults(func=_app("study", "cmd_study"))

    lst = sub.add_parser("list", help="the shipped scenarios, studies and FE designs, a line each")
    lst.set_defaults(func=_app("shipped", "cmd_list"))

    cac = sub.add_parser("cache", help="where the built FMUs are cached (PCOSIM_CACHE overrides it) and what "
                                       "it holds; --clear empties it")
    cac.add_argument("--clear", action="store_true", help="remove every cached FMU")
    cac.set_defaults(func=_app("shipped", "cmd_cache"))

    ana = sub.add_parser("analytic", help="closed-form ASM2 computations")
    asub = ana.add_subparsers(dest="analytic_command", required=True, metavar="SUBCOMMAND")

    rec = asub.add_parser("receptance", help="poles and receptances H11, H12, H21 at one (v, f, L)")
    rec.add_argument("--speed-kmh", type=float, required=True, help="v [km/h], >= 0")
    rec.add_argument("--freq-hz", type=float, required=True, help="Omega/(2 pi) [Hz], any real value")
    rec.add_argument("--separation-m", type=float, default=0.0, help="L [m], >= 0 (default 0)")
    _string_options(rec)
    rec.add_argument("--json", action="store_true", help="print one JSON object")
    rec.set_defaults(func=_app("analytic", "cmd_receptance"))

    st = asub.add_parser("steady", help="steady contact forces and sigma of N pantographs, and their interference")
    st.add_argument("--speed-kmh", type=float, required=True, help="v [km/h], > 0")
    st.add_argument("--profile", help="initial contact-wire height over one span (x [m], z [m] columns)")
    st.add_argument("--harmonic", type=_app("analytic", "harmonic_argument"), action="append",
                    metavar="N:AMP_MM[:PHASE_DEG]", help="a harmonic of the height instead of a file (repeatable)")
    st.add_argument("--span-m", type=float, default=None,
                    help=f"span length [m] (default: from the profile file, or {DEFAULT_SPAN_LENGTH:g} with --harmonic)")
    st.add_argument("--pantographs", type=int, default=None, metavar="N",
                    help="number of pantographs, >= 1 (default: 1, or as many as --offsets gives)")
    st.add_argument("--separation-m", type=float, default=None,
                    help="L [m] > 0 between neighbouring pantographs, equally spaced (without --offsets)")
    st.add_argument("--offsets", type=float, nargs="+", default=None, metavar="D",
                    help="each pantograph's distance ahead of the trailing one [m], pantograph 1 (leading) "
                         "first, decreasing, the last 0, e.g. --offsets 400 200 0")
    st.add_argument("--mean-force", type=float, default=None,
                    help="F_m [N] (default: 0.00097 v^2 + 70, Eq. 41); does not change sigma")
    st.add_argument("--fmax-hz", type=float, default=20.0, help="harmonics kept, Omega_n < 2 pi fmax (default 20)")
    st.add_argument("--pantograph", help="TOML file with a [pantograph] table (m, c, k, k_h); default: seed 3-mass")
    _string_options(st)
    st.add_argument("--out", type=folder_path, help="also write contact_force.csv/.png and steady.json to this folder")
    st.add_argument("--json", action="store_true", help="print one JSON object")
    st.set_defaults(func=_app("analytic", "cmd_steady"))

    ad = asub.add_parser("demo", help="the paper's Figs. 4, 9, 17 as PNG plus summary.json")
    ad.add_argument("--out", type=folder_path, default="results/analytic_demo",
                    help="output folder (default results/analytic_demo)")
    ad.set_defaults(func=_app("analytic", "cmd_analytic_demo"))

    fe = sub.add_parser("fe", help="finite-element catenary analyses")
    fsub = fe.add_subparsers(dest="fe_command", required=True, metavar="SUBCOMMAND")
    fst = fsub.add_parser("static", help="initial configuration (z0 profile, wire shapes, droppers) and "
                                         "k_z of a design, CSV/TXT, PNG and fe_static.json")
    fst.add_argument("--design", default="seed", help=f"a shipped design ({', '.join(PRESETS)}) or a "
                                                       "design TOML file; a file that exists wins (default seed)")
    fst.add_argument("--out", type=folder_path, required=True, help="output folder")
    fst.add_argument("--mesh-size", type=float, default=DEFAULT_MESH_SIZE, metavar="M",
                     help=f"largest element length [m], in [{lo:g}, {hi:g}] (default {DEFAULT_MESH_SIZE:g})")
    fst.set_defaults(func=_app("fe_static", "cmd_fe_static"))

    pap = sub.add_parser("paper", help="the seed paper's FE figures beside ASM2 (static part: Figs. 7, 8, "
                                       "10-13, Table 1; dynamic part: Figs. 14-16, 18), PNG and paper.json")
    pap.add_argument("--out", type=folder_path, required=True, help="output folder")
    pap.add_argument("--parts", default="static,dynamic", metavar="LIST",
                     help="comma-separated parts to compute (default static,dynamic; others kept in paper.json)")
    pap.add_argument("--mesh-size", type=float, default=DEFAULT_MESH_SIZE, metavar="M",
                     help=f"FE element length [m], in [{lo:g}, {hi:g}] (default {DEFAULT_MESH_SIZE:g})")
    _worker_options(pap, 2, "the dynamic part's FE runs: ")
    pap.add_argument("--quick", action="store_true",
                     help="dynamic part: 3 speeds and 2 separations only (a check, not the figures)")
    pap.add_argument("--no-progress", action="store_true", help="no progress bar")
    pap.set_defaults(func=_app("paper", "cmd_paper"))
    return parser


def _worker_options(p, default_jobs: int, what: str = "") -> None:
    """--jobs, --scheduler, --dask-local: where the runs go."""
    p.add_argument("--jobs", type=int, default=default_jobs, metavar="N",
                   help=f"{what}local worker processes (default {default_jobs}; 1: in this process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help=f"{what}on the Dask cluster of this scheduler (e.g. tcp://host:8786)")
    p.add_argument("--dask-local", type=int, default=None, metavar="N",
                   help=f"{what}on a Dask LocalCluster of N worker processes started for them")


def _stdout_open() -> bool:
    """Whether standard output can still be written (its reader has not gone)."""
    try:
        sys.stdout.flush()
        return True
    except (BrokenPipeError, ValueError):
        return False


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 done, 1 a failed run or a bug, 2 bad
    input, 130 interrupted)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    args.started = STARTED if argv is None else time.perf_counter()
    try:
        with np.errstate(all="ignore"):  # numerical range problems are reported, not warned
            return int(args.func(args) or 0)
    except InputError as exc:
        print(f"pcosim: error: {exc}".splitlines()[0], file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `pcosim ... | head`; any other pipe's is a bug
        if _stdout_open():
            traceback.print_exc()
            print("pcosim: internal error (the traceback above is a bug in pcosim; please report it)",
                  file=sys.stderr)
            return 1
        sys.stderr.close()
        return 0
    except KeyboardInterrupt as exc:
        print(f"pcosim: interrupted {exc}".rstrip(), file=sys.stderr)
        return 130
    except Exception:  # not the input's fault: a bug, shown as one
        traceback.print_exc()
        print("pcosim: internal error (the traceback above is a bug in pcosim; please report it)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
