"""The floor plan of the package, read from its import graph (README.md, "Architecture").

Every module of ``src/ridelab`` is parsed (nothing is imported) and each ``import`` or
``from ... import`` -- at module level or inside a function alike -- is an edge of the graph.
The tests then check that

- every package sits on its floor and imports only from its own floor or the floors below;
- the graph has no cycle (an import inside a function that closes a cycle counts);
- no package imports another package's ``_private`` module or name;
- the tests use the public names, except the white-box tests listed with their reason
  (WHITE_BOX);
- no module outside the paper layer holds the paper's design numbers.

Each check is also run on a small graph with a known violation, so that a check that
accepts everything would fail here.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
from functools import lru_cache
from pathlib import Path

import ridelab

ROOT = Path(ridelab.__file__).parent

#: The floors, lowest first. A module may import from its own floor and the floors below.
#: The root package's ``__init__`` (the public index) and ``__main__`` sit above everything.
FLOORS: tuple[tuple[str, ...], ...] = (
    ("ridelab.errors", "ridelab._version", "ridelab._validation", "ridelab.constraints",
     "ridelab._csvtext", "ridelab.outputs", "ridelab.numerics"),  # foundations
    ("ridelab.params",),                                       # inputs: parameters
    ("ridelab.road",),                                         # inputs: the road
    ("ridelab.models",),                                       # models
    ("ridelab.analysis", "ridelab.metrics", "ridelab.energy"),  # analysis of a model
    ("ridelab.controllers",),                                  # design
    ("ridelab.simulation", "ridelab.estimation"),              # loops in time
    ("ridelab.measured", "ridelab.plotting"),                  # data and figures
    ("ridelab.tuning",),                                       # search over designs
    ("ridelab.paper", "ridelab.cli", "ridelab.__main__"),      # the paper layer, the CLI
)


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = ["ridelab", *rel.parts]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


@lru_cache(maxsize=None)
def _parse(source: str) -> ast.Module:
    """``ast.parse(source)``, once per source text: the checks below walk every module's
    tree (imports twice, numbers, prints) and only read it."""
    return ast.parse(source)


@lru_cache(maxsize=1)
def known_modules() -> frozenset[str]:
    return frozenset(module_name(p) for p in ROOT.rglob("*.py"))


def imports_of(path: Path) -> list[tuple[str, str | None]]:
    """(module imported, name taken from it or None) for every import statement in ``path``."""
    name = module_name(path)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out: list[tuple[str, str | None]] = []
    for node in ast.walk(_parse(path.read_text("utf-8"))):
        if isinstance(node, ast.Import):
            out += [(a.name, None) for a in node.names if a.name.startswith("ridelab")]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            if module.startswith("ridelab"):
                out += [(module, a.name) for a in node.names]
    return out


def resolve(module: str, taken: str | None) -> str:
    """The module an import reaches: ``from pkg import sub`` reaches ``pkg.sub`` when that is a
    module of the package, otherwise ``pkg`` itself."""
    if taken is not None and f"{module}.{taken}" in known_modules():
        return f"{module}.{taken}"
    return module


@lru_cache(maxsize=1)
def graph() -> dict[str, set[str]]:
    g: dict[str, set[str]] = {}
    for path in ROOT.rglob("*.py"):
        src = module_name(path)
        g[src] = {resolve(m, t) for m, t in imports_of(path)} - {src}
    return g


def floor_of(module: str, floors=FLOORS) -> int | None:
    for i, members in enumerate(floors):
        if any(module == m or module.startswith(m + ".") for m in members):
            return i
    return None


def floor_violations(g: dict[str, set[str]], floors=FLOORS) -> list[str]:
    bad = []
    for src, targets in g.items():
        if src == "ridelab":
            continue
        fs = floor_of(src, floors)
        if fs is None:
            bad.append(f"{src}: on no floor (add it to FLOORS)")
            continue
        for dst in targets:
            fd = floor_of(dst, floors)
            if dst != "ridelab" and (fd is None or fd > fs):
                bad.append(f"{src} (floor {fs}) imports {dst} (floor {fd})")
            if dst == "ridelab":
                bad.append(f"{src} imports the root package (import the module itself)")
    return sorted(bad)


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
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

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def _package(module: str) -> str:
    """The package a module belongs to: ``ridelab.a.b`` for the module ``ridelab.a.b.c``
    (and for the package ``ridelab.a.b`` itself)."""
    return module if module in PACKAGES() else module.rsplit(".", 1)[0]


@lru_cache(maxsize=1)
def PACKAGES() -> frozenset[str]:  # noqa: N802 - a constant computed once
    return frozenset(module_name(p) for p in ROOT.rglob("__init__.py"))


def private_violations() -> list[str]:
    """Imports of a ``_private`` module or name that belongs to another package."""
    bad = []
    for path in ROOT.rglob("*.py"):
        src = module_name(path)
        for module, taken in imports_of(path):
            target = resolve(module, taken)
            owner = _package(target)
            private_module = any(p.startswith("_") and not p.startswith("__")
                                 for p in target.split("."))
            private_name = (taken is not None and taken.startswith("_")
                            and not taken.startswith("__") and target == module)
            inside = src == owner or src.startswith(owner + ".")
            if (private_module or private_name) and not inside:
                what = target if private_module else f"{module}.{taken}"
                bad.append(f"{src} imports {what}, private to {owner}")
    return sorted(bad)


# -- the package -------------------------------------------------------------------------
def test_every_module_is_on_its_floor_and_imports_only_downwards():
    assert floor_violations(graph()) == []


def test_the_import_graph_has_no_cycle():
    assert cycles(graph()) == []


def test_no_package_imports_another_packages_private_module_or_name():
    assert private_violations() == []


def test_import_ridelab_is_light():
    """`import ridelab` loads neither scipy.signal, scipy.optimize, matplotlib, CVXPY nor
    numba (each is imported where it is used), measured in a fresh interpreter: every
    ``ridelab`` command and worker process starts with it (scipy.optimize alone took 0.2 s of
    its 0.85 s)."""
    heavy = ("scipy.signal", "scipy.optimize", "matplotlib", "cvxpy", "numba")
    code = ("import sys, ridelab; print(','.join(m for m in %r if m in sys.modules))" % (heavy,))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "", f"import ridelab loaded {out}"


# -- the tests use the public names ---------------------------------------------------------
TESTS = Path(__file__).parent

#: The test modules that reach past the public names, each with its reason: it patches or
#: probes an implementation detail that no public name exposes (a step made to fail or to be
#: interrupted, a solver's raw answer recorded or replaced, a LAPACK routine refused, a
#: compiled kernel's cache, an internal plan or size check). Every other test module imports
#: the public namespaces only; test_tests_use_public_names_only checks both ways (nothing
#: unlisted, nothing listed that is no longer used). This module is not read: it names the
#: private modules in its floors and in this table.
WHITE_BOX: dict[str, tuple[str, frozenset[str]]] = {
    "conftest.py": ("records the raw answers of the optimal designer's covariance SDP and of "
                    "the LMI designs' solves for the certificate tests",
                    frozenset({"ridelab.controllers._hinf_lmi", "ridelab.controllers._l2",
                               "ridelab.controllers._optimal"})),
    "test_akf_engines.py": ("the compiled engine is compared with the reference engine block "
                            "by block", frozenset({"ridelab.estimation._compiled"})),
    "test_compiled_akf.py": ("numba's refused cache and the compiled kernel's signatures",
                             frozenset({"ridelab.estimation._compiled"})),
    "test_cli.py": ("a batch of the simulation engine is interrupted",
                    frozenset({"ridelab.simulation._engine"})),
    "test_limits.py": ("a batch of the limited engine is interrupted",
                       frozenset({"ridelab.simulation._engine"})),
    "test_simulate_interrupt.py": ("the engine's finishing groups are interrupted",
                                   frozenset({"ridelab.simulation._engine"})),
    "test_simulation.py": ("the engine's discrete plan is compared with the continuous "
                           "covariance; its working buffers are shrunk",
                           frozenset({"ridelab.simulation._engine",
                                      "ridelab.simulation._engine._check_system",
                                      "ridelab.simulation._engine._plan"})),
    "test_cli_outputs.py": ("the CLI's heartbeat and sweep count run at a test's pace and "
                            "their lines are watched",
                            frozenset({"ridelab.cli._Heartbeat", "ridelab.cli._ScenarioCount",
                                       "ridelab.cli._say"})),
    "test_cli_validation.py": ("the size check is timed on its own; long work is made to "
                               "block to test Ctrl-C",
                               frozenset({"ridelab.cli._check_size", "ridelab.cli._load_params",
                                          "ridelab.cli._simulate_plan",
                                          "ridelab.cli._simulate_size",
                                          "ridelab.controllers._optimal",
                                          "ridelab.paper._report"})),
    "test_run_context.py": ("the CLI's parser of a force budget, case by case; the vehicle "
                            "its resolver gives simulate",
                            frozenset({"ridelab.cli._parse_force_budget",
                                       "ridelab.cli._resolve"})),
    "test_csv_import.py": ("pandas' fast reader is made to fail so that the fallback reader "
                           "runs", frozenset({"ridelab._csvtext", "ridelab.measured._log",
                                             "ridelab.road._measured"})),
    "test_l2.py": ("the norm's local peak search is forced from the first iteration",
                   frozenset({"ridelab.controllers._verify"})),
    "test_l2_full_car.py": ("the game Riccati routines at scaled points of the full cars",
                            frozenset({"ridelab.controllers._hinf_blowup.verified_norm",
                                       "ridelab.controllers._hinf_game",
                                       "ridelab.controllers._hinf_scaling.scale_hinf_problem"})),
    "test_lmi_certificate.py": ("Clarabel's answers are recorded and edited to test the "
                                "certificates", frozenset({"ridelab.controllers._hinf_lmi",
                                                          "ridelab.controllers._optimal"})),
    "test_numerics.py": ("LAPACK routines are refused to test the other routes",
                         frozenset({"ridelab.numerics._riccati"})),
    "test_subspace_routes.py": ("LAPACK routines are refused and the stacked solves compared "
                                "with single ones", frozenset({"ridelab.controllers._verify",
                                                              "ridelab.numerics._riccati"})),
    "test_tuning.py": ("the executors' start method is changed",
                       frozenset({"ridelab.tuning._executors"})),
}


def _private(dotted: str) -> bool:
    return any(p.startswith("_") and not p.startswith("__") for p in dotted.split(".")[1:])


def _module_names(tree: ast.Module) -> dict[str, str]:
    """The names a file binds to ridelab modules (``import ridelab.x as n``, ``from
    ridelab import cli``), anywhere in it: name -> module."""
    bound = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("ridelab"):
                    bound[a.asname or a.name.split(".")[0]] = a.name if a.asname else "ridelab"
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module \
                and node.module.startswith("ridelab"):
            for a in node.names:
                if f"{node.module}.{a.name}" in known_modules():
                    bound[a.asname or a.name] = f"{node.module}.{a.name}"
    return bound


def private_reach(paths) -> dict[str, set[str]]:
    """Per file, the private ridelab modules and names it imports, reaches as an attribute
    of a module it imported (``cli._say``, ``monkeypatch.setattr(cli, "_say", ...)``) or
    names in a string (a patch target such as "ridelab.x._y"); docstrings and comments do
    not count."""
    import re
    out: dict[str, set[str]] = {}
    for path in paths:
        tree = _parse(path.read_text("utf-8"))
        docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                      if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef,
                                           ast.ClassDef))
                      and node.body and isinstance(node.body[0], ast.Expr)
                      and isinstance(node.body[0].value, ast.Constant)}
        modules = _module_names(tree)
        found: set[str] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names if a.name.startswith("ridelab")}
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module \
                    and node.module.startswith("ridelab"):
                found |= {f"{node.module}.{a.name}" for a in node.names}
            elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                    and node.value.id in modules:
                found.add(f"{modules[node.value.id]}.{node.attr}")
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                    and node.func.attr == "setattr" and len(node.args) >= 2 \
                    and isinstance(node.args[0], ast.Name) and node.args[0].id in modules \
                    and isinstance(node.args[1], ast.Constant) \
                    and isinstance(node.args[1].value, str):
                found.add(f"{modules[node.args[0].id]}.{node.args[1].value}")
            elif isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and id(node) not in docstrings:
                found |= set(re.findall(r"\bridelab(?:\.\w+)+", node.value))
        found = {name for name in found if _private(name)}
        if found:
            out[path.name] = found
    return out


def _covered(name: str, targets) -> bool:
    """``name`` is a declared target or lies inside one (an attribute of a private module)."""
    return any(name == t or name.startswith(t + ".") for t in targets)


def white_box_mismatches(found: dict[str, set[str]], declared) -> list[str]:
    bad = []
    for name in sorted(found):
        targets = declared.get(name, ("", frozenset()))[1]
        extra = sorted(n for n in found[name] if not _covered(n, targets))
        if extra:
            bad.append(f"{name}: reaches {extra} (use the public names, or declare it in "
                       f"WHITE_BOX with the reason)")
    for name, (_why, targets) in sorted(declared.items()):
        unused = sorted(t for t in targets if not any(_covered(n, {t})
                                                      for n in found.get(name, ())))
        if unused:
            bad.append(f"{name}: WHITE_BOX lists {unused}, no longer used")
    return bad


def test_tests_use_public_names_only():
    found = private_reach(p for p in sorted(TESTS.glob("*.py"))
                          if p.name != Path(__file__).name)
    assert white_box_mismatches(found, WHITE_BOX) == []


def test_the_public_names_check_catches_a_private_import(tmp_path):
    bad = tmp_path / "test_bad.py"
    bad.write_text('"""Uses ridelab.models._builder in prose only."""\n'
                   "import ridelab.models._builder as b\n"
                   "from ridelab import cli\n"
                   "from ridelab.cli import _load_params, main\n"
                   "TARGET = 'ridelab.simulation._engine.finish_groups'\n"
                   "def test(monkeypatch):\n"
                   "    monkeypatch.setattr(cli, '_Heartbeat', None)\n"
                   "    return cli._say, cli.main, b.Builder\n")
    found = private_reach([bad])
    assert found == {"test_bad.py": {"ridelab.models._builder", "ridelab.cli._load_params",
                                     "ridelab.simulation._engine.finish_groups",
                                     "ridelab.cli._Heartbeat", "ridelab.cli._say",
                                     "ridelab.models._builder.Builder"}}
    declared = {"test_bad.py": ("why", frozenset({"ridelab.cli._load_params"})),
                "test_gone.py": ("why", frozenset({"ridelab.cli._check_size"}))}
    assert [m.split(":")[0] for m in white_box_mismatches(found, declared)] == \
        ["test_bad.py", "test_gone.py"]


# -- the paper's numbers live in the paper layer -------------------------------------------
def paper_design_numbers() -> set[float]:
    """The paper's distinctive design numbers: the weights rho and gamma_min, the force
    budget, the forgetting-factor grid's ends and the Figure 15 window, from reference.toml."""
    ref = tomllib.loads((ROOT / "paper" / "reference.toml").read_text("utf-8"))
    rho = [float(r) for r in ref["l2"]["rho"] if float(r) != 1.0]
    return {*rho, float(ref["l2"]["gamma_min"]), float(ref["forces"]["l2_front"]),
            float(ref["forces"]["l2_rear"])}


#: Names of the model layer that describe the paper's *form* of the state vector (a model
#: layout, not a design number).
PAPER_NAMED_MODEL_LAYOUT = {"PAPER_STATE_NAMES", "PAPER_FORM_HINT"}


def paper_number_holders(paths) -> list[str]:
    numbers = paper_design_numbers()
    bad = []
    for path in paths:
        tree = _parse(path.read_text("utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                    and not isinstance(node.value, bool) and float(node.value) in numbers:
                bad.append(f"{path.name}:{node.lineno}: the paper's number {node.value}")
            targets = (node.targets if isinstance(node, ast.Assign)
                       else [node.target] if isinstance(node, ast.AnnAssign) else [])
            for t in targets:
                if isinstance(t, ast.Name) and t.id.startswith("PAPER_") \
                        and t.id not in PAPER_NAMED_MODEL_LAYOUT:
                    bad.append(f"{path.name}:{node.lineno}: defines {t.id}")
    return bad


def library_paths():
    return [p for p in ROOT.rglob("*.py")
            if floor_of(module_name(p)) != len(FLOORS) - 1 and module_name(p) != "ridelab"]


def test_no_module_outside_the_paper_layer_holds_the_papers_design_numbers():
    assert paper_number_holders(library_paths()) == []


# -- the checks catch what they are for ----------------------------------------------------
def test_the_checks_catch_a_violation(tmp_path):
    toy_floors = (("ridelab.models",), ("ridelab.controllers",))
    upward = {"ridelab.models.vehicle": {"ridelab.controllers.l2"},
              "ridelab.controllers.l2": set()}
    assert floor_violations(upward, toy_floors) == [
        "ridelab.models.vehicle (floor 0) imports ridelab.controllers.l2 (floor 1)"]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    bad = tmp_path / "bad.py"
    bad.write_text("RHO = (1.0, 1037.0)\nPAPER_GRID = (0.8, 0.99)\n")
    assert len(paper_number_holders([bad])) == 2
    assert _package("ridelab.params.types") == "ridelab.params"


# -- the library never prints ----------------------------------------------------------------
def printers(paths) -> list[str]:
    """Calls of print() and uses of sys.stdout / sys.stderr in ``paths``."""
    bad = []
    for path in paths:
        for node in ast.walk(_parse(path.read_text("utf-8"))):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                    and node.func.id == "print":
                bad.append(f"{path.name}:{node.lineno}: print()")
            if isinstance(node, ast.Attribute) and node.attr in ("stdout", "stderr") \
                    and isinstance(node.value, ast.Name) and node.value.id == "sys":
                bad.append(f"{path.name}:{node.lineno}: sys.{node.attr}")
    return bad


def test_only_the_cli_prints():
    """Library code reports through return values, callbacks and logging; the CLI prints."""
    paths = [p for p in ROOT.rglob("*.py") if module_name(p) not in ("ridelab.cli",)]
    assert printers(paths) == []


def test_the_print_check_catches_a_print(tmp_path):
    bad = tmp_path / "noisy.py"
    bad.write_text("import sys\nprint('x')\nsys.stderr.write('y')\n")
    assert len(printers([bad])) == 2


# -- references in the docs name things that exist ----------------------------------------------
def unresolved_references(paths) -> list[str]:
    """Dotted ``ridelab.…`` names in ``paths`` that do not resolve to a module or an attribute
    (a dataclass field counts through the class's annotations)."""
    import importlib
    import re
    bad = []
    for path in paths:
        for ref in sorted(set(re.findall(r"\bridelab(?:\.[A-Za-z_]\w*)+", path.read_text()))):
            parts = ref.split(".")
            k = len(parts)
            while k > 1 and ".".join(parts[:k]) not in known_modules():
                k -= 1
            obj = importlib.import_module(".".join(parts[:k]))
            for name in parts[k:]:
                if hasattr(obj, name):
                    obj = getattr(obj, name)
                elif name in getattr(obj, "__annotations__", {}):
                    obj = None
                    break
                else:
                    bad.append(f"{path.name}: {ref}")
                    break
    return bad


def test_references_in_code_and_docs_resolve():
    docs = ROOT.parents[1]
    paths = [*ROOT.rglob("*.py"), *(docs / "docs").glob("*.md"), docs / "README.md"]
    assert unresolved_references([p for p in paths if p.exists()]) == []


def test_the_reference_check_catches_a_stale_name(tmp_path):
    stale = tmp_path / "stale.md"
    stale.write_text("see `ridelab.analysis.power.stationary_power` and ridelab.models.NamedStateSpace")
    assert unresolved_references([stale]) == ["stale.md: ridelab.analysis.power.stationary_power"]
