"""``import dmpjoin`` stays light: numpy and dmpjoin only (the timing itself is in bench/)."""

from __future__ import annotations

import subprocess
import sys


def test_import_loads_no_scipy_and_no_heavy_dependency() -> None:
    code = (
        "import sys, dmpjoin; "
        "heavy = [m for m in ('scipy', 'matplotlib', 'mujoco') if m in sys.modules]; "
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == ""
