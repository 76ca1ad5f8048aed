"""The architecture as the imports show it: the base layer imports nothing of pcosim, the
models no FMI and no master, the master not the applications and, but for its evaluation of
results against the models' closed forms, not the models; no module reaches into another
module's private names."""
import ast
from pathlib import Path

from orchestrator.build import REPO_ROOT

PACKAGES = ("pcosim_base", "pantograph_model", "catenary_model", "orchestrator")
#: what each layer may import, of pcosim's packages and the FMI libraries
ALLOWED = {
    "pcosim_base": {"pcosim_base"},
    "pantograph_model": {"pcosim_base", "pantograph_model"},
    "catenary_model": {"pcosim_base", "pantograph_model", "catenary_model"},
    "orchestrator": {"pcosim_base", "pantograph_model", "orchestrator", "fmpy", "pythonfmu"},
    "orchestrator.evaluation": {"pcosim_base", "pantograph_model", "catenary_model", "orchestrator"},
    "orchestrator.apps": {"pcosim_base", "pantograph_model", "catenary_model", "orchestrator", "orchestrator.apps",
                          "fmpy", "pythonfmu"},
}
WATCHED = {"pcosim_base", "pantograph_model", "catenary_model", "orchestrator", "fmpy", "pythonfmu", "libcosimpy"}


def _modules():
    for pkg in PACKAGES:
        for path in sorted((REPO_ROOT / pkg).rglob("*.py")):
            name = ".".join(path.relative_to(REPO_ROOT).with_suffix("").parts)
            yield name.removesuffix(".__init__"), path


def _imports(name: str, path: Path):
    """(imported module, imported names) of every import statement, relative ones resolved."""
    is_pkg = path.name == "__init__.py"
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, []
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base[: len(base) - node.level + (1 if is_pkg else 0)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            yield mod, [a.name for a in node.names]


def _layer(name: str) -> str:
    for sub in ("orchestrator.apps", "orchestrator.evaluation"):
        if name.startswith(sub):
            return sub
    return name.split(".")[0]


def _violations(name: str, path: Path) -> list[str]:
    allowed = ALLOWED[_layer(name)]
    out = []
    for mod, names in _imports(name, path):
        top = mod.split(".")[0]
        if top not in WATCHED:
            continue
        target = "orchestrator.apps" if mod.startswith("orchestrator.apps") else top
        if target not in allowed:
            out.append(f"{name} imports {mod}")
        private = [n for n in names if n.startswith("_") and not n.startswith("__")]
        if private:
            out.append(f"{name} imports {private} from {mod}")
        if any(part.startswith("_") and not part.startswith("__") for part in mod.split(".")):
            out.append(f"{name} imports the private module {mod}")
    return out


def test_imports_follow_the_layers():
    modules = list(_modules())
    assert len(modules) > 40  # the whole tree was read
    bad = [v for name, path in modules for v in _violations(name, path)]
    assert not bad, "\n".join(bad)
