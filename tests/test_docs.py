"""The documentation: the worked examples run and print what the docs show, and the site builds
with zero warnings (Sphinx ``-W``: every warning is an error).

Each script in ``examples/`` runs in a fresh interpreter on the ridelab these tests import; its
output must match the stored output that the docs include (``examples/output/NAME.txt``), and
a number in it must say what the example claims (an active design below the passive RMS...).
After a deliberate change of an example or of ridelab's numbers, regenerate the stored output
with ``python examples/NAME.py > examples/output/NAME.txt``.
"""

import gc
import importlib
import importlib.util
import os
import pkgutil
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import ridelab

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
DOCS = ROOT / "docs"

def _load_api_extension():
    """docs/_ext/ridelab_api.py, the Sphinx extension that names the documented packages."""
    spec = importlib.util.spec_from_file_location("ridelab_api", DOCS / "_ext" / "ridelab_api.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


ridelab_api = _load_api_extension()

NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")

#: Public modules without a page of their own, and why.
NOT_IN_API = {"ridelab.cli": "the command line: `ridelab COMMAND --help` and the README"}


def _run(script: str, timeout_s: float) -> str:
    """Run ``examples/<script>.py`` in a fresh interpreter (it must exit 0); its stdout."""
    env = dict(os.environ)
    src = str(Path(ridelab.__file__).resolve().parents[1])   # the ridelab under test
    env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    proc = subprocess.run([sys.executable, str(EXAMPLES / f"{script}.py")], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout_s)
    assert proc.returncode == 0, f"{script}.py exited {proc.returncode}:\n{proc.stderr}"
    return proc.stdout


def _last_digit_unit(token: str) -> float:
    """One unit in the last printed digit of a number as printed (``0.02919`` -> 1e-5)."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def _assert_matches_stored(script: str, out: str):
    """The output equals the stored one word for word, and each number to one unit in its
    last printed digit: a value that lies on a rounding boundary of its printed precision
    may round either way on another CPU (the computations agree to ~1e-12 relative, far
    below every printed precision), anything more is a changed result."""
    stored = (EXAMPLES / "output" / f"{script}.txt").read_text()
    hint = f"regenerate: python examples/{script}.py > examples/output/{script}.txt"
    got, want = out.splitlines(), stored.splitlines()
    assert len(got) == len(want), f"{len(got)} lines printed, {len(want)} stored; {hint}"
    for line, expected in zip(got, want):
        assert NUMBER.sub("#", line).split() == NUMBER.sub("#", expected).split(), \
            f"printed {line!r}, stored {expected!r}; {hint}"
        for a, e in zip(NUMBER.findall(line), NUMBER.findall(expected)):
            assert abs(float(a) - float(e)) <= 1.0001 * _last_digit_unit(e), \
                f"printed {a} where {e} is stored in {line!r}; {hint}"


def _page(name: str) -> str:
    """A page of docs/ with its line breaks as single spaces."""
    return " ".join((DOCS / name).read_text().split())


def _row(out: str, name: str) -> list[float]:
    """The numbers of the table row that starts with ``name``."""
    line = next(l for l in out.splitlines() if l.split() and l.split()[0] == name)
    return [float(x) for x in NUMBER.findall(line.split(None, 1)[1])]


def test_getting_started_example():
    out = _run("getting_started", 60)
    _assert_matches_stored("getting_started", out)
    assert "plant: 22 states" in out
    assert re.search(r"gamma_min = 13\.2\d\d", out)   # the README's number
    passive, l2, ratio = _row(out, "head_acc_m_s2")
    assert l2 < 0.1 * passive and ratio == pytest.approx(l2 / passive, abs=1e-3)
    # the cost of the comfort: more suspension travel, and forces where passive has none
    assert _row(out, "sws_front_m")[1] > _row(out, "sws_front_m")[0]
    assert _row(out, "force_front_n")[0] == 0 and _row(out, "force_front_n")[1] > 0
    # the numbers that the page's "Reading the numbers" quotes are the printed ones
    page = _page("getting-started.md")
    assert f"removes about {round(100 * (1 - l2 / passive))} % of the head" in page
    growth = [_row(out, s)[2] for s in ("sws_front_m", "sws_rear_m", "dtd_front_m",
                                        "dtd_rear_m")]
    assert f"grow by {min(growth):.1f}–{max(growth):.1f} times" in page
    front, rear = _row(out, "force_front_n")[1], _row(out, "force_rear_n")[1]
    assert f"deliver {front:.0f} N and {rear:.0f} N RMS" in page
    gamma = re.search(r"gamma_min = ([\d.]+)", out).group(1)
    assert f"ridelab finds {gamma} where" in page


def test_my_vehicle_example():
    out = _run("my_vehicle", 60)
    _assert_matches_stored("my_vehicle", out)
    # the file's values took effect on top of the preset
    assert "body mass 900 kg (preset 690), road class C at 15 m/s" in out
    m = re.search(r"passive ([\d.]+) m/s\^2, L2 ([\d.]+) m/s\^2 \(([\d.]+) % lower\)", out)
    passive, l2, lower = (float(g) for g in m.groups())
    assert l2 < passive and lower == pytest.approx(100 * (1 - l2 / passive), abs=0.2)
    # the design is for this vehicle: the paper's car has gamma_min 13.258, this one more
    gamma = float(re.search(r"gamma_min = ([\d.]+)", out).group(1))
    assert gamma > 14


def test_controller_from_matlab_example():
    out = _run("controller_from_matlab", 60)
    _assert_matches_stored("controller_from_matlab", out)
    # the sign and the by-name mapping of the MATLAB gain
    assert "loaded gain equals -K_matlab mapped by name: True" in out
    passive, matlab, l2 = _row(out, "head_acc_m_s2")
    assert matlab < passive and l2 < matlab
    # the LQR gain improves on passive in every weighted signal it prints
    for signal in ("seat_acc_m_s2", "sws_front_m", "dtd_front_m"):
        assert _row(out, signal)[1] < _row(out, signal)[0], signal
    # what the page says about them
    page = _page("examples.md")
    front, rear = _row(out, "force_front_n")[1:], _row(out, "force_rear_n")[1:]
    assert f"with {front[0]:.0f} N and {rear[0]:.0f} N RMS (front, rear)" in page
    assert "more than ten times lower" in page and matlab / l2 > 10
    assert "about five times the force" in page and 4.5 < front[1] / front[0] < 5.5


def test_sweep_on_dask_example():
    out = _run("sweep_on_dask", 120)
    _assert_matches_stored("sweep_on_dask", out)
    # 3 classes x 3 speeds x 2 controllers x (14 signals + 4 cost rows), on the two workers
    assert "324 rows from 2 Dask workers" in out
    assert "the ratio is the same for every road class (to 1e-6): True" in out
    # each class is twice as rough as the one before: every RMS doubles (the page says so;
    # the table prints 6 significant digits)
    passive = out.split("head_acc_m_s2 RMS, passive:")[1].split("\n\n")[0]
    a, b, c = (_row(passive, road_class) for road_class in "ABC")
    for lower, higher in ((a, b), (b, c)):
        assert all(abs(h / l - 2) < 1e-4 for l, h in zip(lower, higher)), (lower, higher)
    assert "so every RMS doubles" in _page("examples.md")
    ratios = out.split("L2 / passive, head_acc_m_s2:")[1]
    for road_class in "ABC":
        values = _row(ratios, road_class)
        assert len(values) == 3 and all(0 < v < 1 for v in values), values


def test_every_public_module_has_an_api_page():
    """A new public package appears in the API reference (or here, with the reason)."""
    public = {"ridelab"}
    for info in pkgutil.walk_packages(ridelab.__path__, "ridelab."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            public.add(info.name)
    documented = set(ridelab_api.DOCUMENTED) | {"ridelab"}
    assert public - documented == set(NOT_IN_API), sorted(public - documented)
    toc = (DOCS / "api" / "index.rst").read_text().split()
    for name in documented:
        page = DOCS / "api" / f"{name}.rst"
        assert page.is_file() and name in toc, name
        assert f".. automodule:: {name}" in page.read_text(), name
    # ``__all__`` names only: no page documents a private module
    for page in (DOCS / "api").glob("*.rst"):
        assert "._" not in page.read_text(), page.name


def test_every_example_is_in_the_docs_and_tested():
    included = set(re.findall(r"\{literalinclude\} \.\./examples/(\w+)\.py",
                              (DOCS / "getting-started.md").read_text()
                              + (DOCS / "examples.md").read_text()))
    scripts = {p.stem for p in EXAMPLES.glob("*.py")}
    tested = {name.removeprefix("test_").removesuffix("_example")
              for name in globals() if name.endswith("_example")}
    assert scripts == included == tested
    assert {p.stem for p in (EXAMPLES / "output").glob("*.txt")} == scripts


#: Seconds the documentation build may take.
DOCS_TIMEOUT_S = 600


def _sphinx(argv: list[str], log: Path) -> int:
    """``python -m sphinx ARGV`` run from the repository root, its output in ``log``; its
    exit status. On Linux the build runs in a fork of this process, which has NumPy, SciPy
    and ridelab imported already (1.7 s of the build's 13 s CPU); elsewhere, and where fork
    is unavailable, in a new interpreter."""
    if not sys.platform.startswith("linux"):
        with open(log, "w") as out:
            return subprocess.run([sys.executable, "-m", "sphinx", *argv], cwd=ROOT,
                                  stdout=out, stderr=subprocess.STDOUT,
                                  timeout=DOCS_TIMEOUT_S).returncode
    import warnings
    with warnings.catch_warnings():
        # Python >= 3.12 warns that a fork of a multi-threaded process (pytest-xdist's worker
        # has threads) may deadlock: the child uses none of their state (it writes to its
        # own files, builds and exits)
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid == 0:            # the child: build, then exit without this process's exit code
        status = 70
        # the objects inherited from this worker are not Sphinx's: out of its collector's
        # walks (measured: the collector took 3.4 s of a 17 s build at the default
        # thresholds, 1.2 s at the suite's, tests/conftest.py)
        gc.freeze()
        try:
            fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            sys.stdout = sys.stderr = open(fd, "w", buffering=1, closefd=False)  # noqa: SIM115
            os.chdir(ROOT)
            from sphinx.cmd.build import build_main
            status = build_main(argv)
        except BaseException:       # noqa: BLE001 - reported in the log, then the exit
            import traceback
            traceback.print_exc()
        finally:
            sys.stdout.flush()
            os._exit(status)
    deadline = time.monotonic() + DOCS_TIMEOUT_S
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            raise AssertionError(f"the docs build took more than {DOCS_TIMEOUT_S} s")
        time.sleep(0.05)


def test_docs_build_without_warnings(tmp_path):
    """``python -m sphinx -W --keep-going -b html docs DIR``: zero warnings, every page."""
    importlib.import_module("sphinx")
    importlib.import_module("myst_parser")
    log = tmp_path / "sphinx.log"
    status = _sphinx(["-W", "--keep-going", "-q", "-b", "html", str(DOCS),
                      str(tmp_path / "html")], log)
    output = log.read_text()
    assert status == 0 and "WARNING" not in output and "ERROR" not in output, output
    pages = {p.relative_to(tmp_path / "html").as_posix()
             for p in (tmp_path / "html").rglob("*.html")}
    expected = {"index.html", "getting-started.html", "examples.html", "architecture.html",
                "theory.html", "models.html", "nomenclature.html", "api/index.html"}
    expected |= {f"api/{name}.html" for name in ridelab_api.DOCUMENTED}
    assert expected <= pages, sorted(expected - pages)
    # the API reference documents the public names: one from each end of the floors
    models = (tmp_path / "html" / "api" / "ridelab.models.html").read_text()
    assert 'id="ridelab.models.NamedStateSpace"' in models
    tuning = (tmp_path / "html" / "api" / "ridelab.tuning.html").read_text()
    assert 'id="ridelab.tuning.run_sweep"' in tuning
