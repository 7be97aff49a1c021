"""``ridelab reproduce --quick`` (target <= 30 s) and the full run (target <= 3 min) on this
machine, each run in a fresh process through the CLI; the report's own stage times are
printed beside the wall time."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS_S = {"quick": 30.0, "full": 180.0}


def _run(quick: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "report"
        cmd = [sys.executable, "-m", "ridelab", "reproduce", "--out", str(out), "--quiet"]
        if quick:
            cmd.append("--quick")
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        summary = json.loads((out / "summary.json").read_text())
    return {"wall_s": wall, "stages": {s["name"]: s["seconds"] for s in summary["stages"]}}


def main(quick: bool = False) -> dict:
    """``quick=True`` times only ``--quick``."""
    results = {"quick": _run(True)}
    if not quick:
        results["full"] = _run(False)
    print(f"{'run':6s} {'wall [s]':>9s} {'target [s]':>10s}  verdict")
    for name, r in results.items():
        ok = r["wall_s"] <= TARGETS_S[name]
        print(f"{name:6s} {r['wall_s']:9.1f} {TARGETS_S[name]:10.0f}  {'ok' if ok else 'MISSED'}")
        for stage, sec in r["stages"].items():
            print(f"         {sec:7.2f} s  {stage}")
    return results


if __name__ == "__main__":
    main()
