"""Start-up costs: ``import dmpjoin`` and the first rollout in a fresh process.

Each figure is the best of several fresh interpreters (``python -c ...``), so it includes
everything a user's first call pays: imports, discretisation, kernel set-up. Also counts
the Python frames between :meth:`Primitive.rollout` and the recurrence. Run with
``python bench/startup.py [--repeats N]``; targets: import <= 0.25 s, first rollout <= 20 ms.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

IMPORT = """
import time
t0 = time.perf_counter()
import dmpjoin
print(time.perf_counter() - t0)
"""

FIRST_ROLLOUT = """
import sys, time
import dmpjoin
primitive = dmpjoin.load(sys.argv[1])
t0 = time.perf_counter()
primitive.rollout()
print(time.perf_counter() - t0)
"""

#: Python frames from rollout() down to the function that runs the recurrence.
FRAMES = """
import sys
import numpy as np
import dmpjoin
primitive = dmpjoin.load(sys.argv[1])
targets = set(sys.argv[2].split(","))
depths = []

def profile(frame, event, arg):
    name = getattr(arg, "__name__", None) if event == "c_call" else frame.f_code.co_name
    if event in ("call", "c_call") and name in targets:
        depth, f = 0, frame if event == "c_call" else frame.f_back
        while f is not None and f.f_code.co_name != "rollout":
            depth, f = depth + 1, f.f_back
        if f is not None:
            depths.append(depth + 1)

sys.setprofile(profile)
primitive.rollout()
sys.setprofile(None)
print(max(depths) if depths else -1)
"""


def fresh(code: str, *args: str) -> float:
    """Run ``code`` in a fresh interpreter; the number it prints."""
    out = subprocess.run(
        [sys.executable, "-c", code, *args], check=True, capture_output=True, text=True
    )
    return float(out.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument(
        "--recurrence",
        default="run_recurrence",
        help="comma-separated names of the function(s) that run the recurrence",
    )
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    import numpy as np

    import dmpjoin
    from dmpjoin.datasets import lasa_shapes

    with tempfile.TemporaryDirectory() as tmp:
        path = str(Path(tmp) / "primitive.json")
        _, t, y = lasa_shapes()[0]
        primitive = dmpjoin.fit(dmpjoin.Demonstration(t, y), dmpjoin.ModifiedDMP(n_kernels=50))
        dmpjoin.save(primitive, path)
        import_s = min(fresh(IMPORT) for _ in range(args.repeats))
        first_s = min(fresh(FIRST_ROLLOUT, path) for _ in range(args.repeats))
        frames = int(fresh(FRAMES, path, args.recurrence))
    results = {"import_s": import_s, "first_rollout_s": first_s, "frames_to_recurrence": frames}
    print(f"import dmpjoin: {import_s * 1e3:.0f} ms (target <= 250 ms)")
    print(f"first rollout in a fresh process: {first_s * 1e3:.1f} ms (target <= 20 ms)")
    print(f"Python frames from rollout() to the recurrence: {frames}")
    del np
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
