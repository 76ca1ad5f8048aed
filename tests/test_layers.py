"""The architecture as the imports show it.

The layers, each importing only those before it (and itself):

    base (pcosim_base) <- models (pantograph_model <- catenary_model) <- FMUs (pcosim_fmus)
        <- master (orchestrator) <- applications (orchestrator.apps)

with one exception: the master's evaluation of results against the models' closed forms
(``orchestrator.evaluation``) may use the models, which the rest of the master may not. The
FMI libraries are for the FMUs (pythonfmu) and the master (fmpy, pythonfmu) only. No module
imports another module's private names, no two modules import each other even through
others (an import inside a function counts), and no Python file of the tree exceeds 500 lines.
"""
import ast
from pathlib import Path

from tests.helpers import REPO_ROOT

#: {package: its folder in the repository}
PACKAGES = {"pcosim_base": "pcosim_base", "pantograph_model": "pantograph_model",
            "catenary_model": "catenary_model", "pcosim_fmus": "fmus", "orchestrator": "orchestrator"}
BASE = {"pcosim_base"}
MODELS = BASE | {"pantograph_model", "catenary_model"}
FMUS = MODELS | {"pcosim_fmus", "pythonfmu"}
MASTER = BASE | {"pcosim_fmus", "orchestrator", "fmpy", "pythonfmu"}
#: what each layer may import, of pcosim's packages and the FMI libraries
ALLOWED = {
    "pcosim_base": BASE,
    "pantograph_model": BASE | {"pantograph_model"},
    "catenary_model": MODELS,
    "pcosim_fmus": FMUS,
    "orchestrator": MASTER,
    "orchestrator.evaluation": MASTER | MODELS,
    "orchestrator.apps": MASTER | MODELS | {"orchestrator.apps"},
}
WATCHED = set(PACKAGES) | {"fmpy", "pythonfmu", "libcosimpy", "ecospy"}
MAX_LINES = 500


def _modules():
    for pkg, folder in PACKAGES.items():
        root = REPO_ROOT / folder
        for path in sorted(root.rglob("*.py")):
            name = ".".join((pkg,) + path.relative_to(root).with_suffix("").parts)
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
        if name == sub or name.startswith(sub + "."):
            return sub
    return name.split(".")[0]


def _violations(name: str, imports) -> list[str]:
    """What the imports ``imports`` ((module, names), ...) of module ``name`` break."""
    allowed = ALLOWED[_layer(name)]
    out = []
    for mod, names in imports:
        top = mod.split(".")[0]
        if top not in WATCHED:
            continue
        target = _layer(mod) if top == "orchestrator" and _layer(mod) == "orchestrator.apps" else top
        if target not in allowed:
            out.append(f"{name} ({_layer(name)}) imports {mod}")
        private = [n for n in names if n.startswith("_") and not n.startswith("__")]
        if private:
            out.append(f"{name} imports {private} from {mod}")
        if any(part.startswith("_") and not part.startswith("__") for part in mod.split(".")):
            out.append(f"{name} imports the private module {mod}")
    return out


def test_imports_follow_the_layers():
    modules = list(_modules())
    assert len(modules) > 60  # the whole tree was read
    bad = [v for name, path in modules for v in _violations(name, _imports(name, path))]
    assert not bad, "\n".join(bad)


def test_the_rules_catch_a_crossing():
    """The check itself: a master module importing a model, a model importing the FMU layer
    and the base importing a model are each reported."""
    cases = {"orchestrator.run": "import catenary_model\n", "catenary_model.fe.x": "from pcosim_fmus import lumped\n",
             "pcosim_base.x": "from pantograph_model import PantographParameters\n",
             "orchestrator.evaluation.x": "from ..apps import cli\n"}
    for name, code in cases.items():
        assert any(" imports " in v for v in _violations(name, _imports_of(name, code))), name
    assert not _violations("orchestrator.evaluation.x", _imports_of("orchestrator.evaluation.x", "import catenary_model"))


def _imports_of(name: str, code: str):
    """(imported module, imported names) of the imports in ``code`` of module ``name``."""
    tree = ast.parse(code)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from ((a.name, []) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = name.split(".")[: len(name.split(".")) - node.level] if node.level else []
            yield ".".join(base + ([node.module] if node.module else [])), [a.name for a in node.names]


def _graph() -> dict[str, set[str]]:
    """{module: the modules of the tree it imports}, an import of a name from a package
    counted as an import of the submodule of that name when there is one."""
    modules = dict(_modules())
    graph = {m: set() for m in modules}
    for m, path in modules.items():
        for mod, names in _imports(m, path):
            for target in [mod] + [f"{mod}.{n}" for n in names]:
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target != m:
                    graph[m].add(target)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_no_import_circles():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]  # the check itself
    circles = _cycles(_graph())
    assert not circles, "\n".join(" <-> ".join(c) for c in circles)


def test_no_python_file_over_500_lines():
    files = [p for p in REPO_ROOT.rglob("*.py") if ".git" not in p.parts and "build" not in p.parts]
    assert len(files) > 100
    long = {str(p.relative_to(REPO_ROOT)): n for p in files if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long
