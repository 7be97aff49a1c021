"""The library never imports the paper layer or the CLI (style.md: layers)."""

import ast
from pathlib import Path

import ridelab

ROOT = Path(ridelab.__file__).parent
FORBIDDEN = ("ridelab.paper", "ridelab.cli")


def _absolute_imports(path: Path):
    rel = path.relative_to(ROOT)
    package = ["ridelab", *rel.parts[:-1]]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            yield module
            yield from (f"{module}.{a.name}" for a in node.names)


def _violates(name: str) -> bool:
    return any(name == f or name.startswith(f + ".") for f in FORBIDDEN)


def test_library_does_not_import_paper_or_cli():
    offenders = []
    for path in ROOT.rglob("*.py"):
        rel = path.relative_to(ROOT)
        if rel.parts[0] in ("paper", "cli.py", "__main__.py"):
            continue
        offenders += [f"{rel}: {m}" for m in _absolute_imports(path) if _violates(m)]
    assert not offenders, offenders


def test_the_check_itself_catches_a_violation(tmp_path):
    assert _violates("ridelab.paper.reference") and not _violates("ridelab.models.paper_form")


def test_import_ridelab_is_light():
    """`import ridelab` loads neither scipy.signal, matplotlib, CVXPY nor numba (each is
    imported where it is used), measured in a fresh interpreter."""
    import subprocess
    import sys
    heavy = ("scipy.signal", "matplotlib", "cvxpy", "numba")
    code = ("import sys, ridelab; print(','.join(m for m in %r if m in sys.modules))" % (heavy,))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "", f"import ridelab loaded {out}"
