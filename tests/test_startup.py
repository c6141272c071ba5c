"""``import dmpjoin`` stays light: numpy and dmpjoin only (the timing itself is in bench/);
what a first write imports can be imported ahead (``writer.load_dependencies``)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def test_import_loads_no_scipy_and_no_heavy_dependency() -> None:
    code = (
        "import sys, dmpjoin; "
        "heavy = [m for m in ('scipy', 'matplotlib', 'mujoco') if m in sys.modules]; "
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == ""


def test_load_dependencies_imports_what_a_first_write_would(tmp_path: Path) -> None:
    # a saved set, read in a fresh process: its first write times and learns connectors
    from dmpjoin.handwriting import learn_letters, save_letters
    from recorded import make_folder

    path = tmp_path / "set.json"
    save_letters(learn_letters(make_folder(tmp_path / "hand", "noa")), path)
    code = (
        "import sys; from dmpjoin.handwriting import load_letters, write; "
        "from dmpjoin.handwriting.writer import load_dependencies; "
        f"letters = load_letters({str(path)!r}); "
        "load_dependencies() if sys.argv[1] == 'load' else None; "
        "before = set(sys.modules); write('noon anna', letters); "
        "print(','.join(sorted(m for m in set(sys.modules) - before if m.startswith('scipy.'))))"
    )

    def imported(arg: str) -> set[str]:
        run = [sys.executable, "-c", code, arg]
        out = subprocess.run(run, check=True, capture_output=True, text=True).stdout.strip()
        return set(out.split(",")) - {""}

    assert {"scipy.interpolate", "scipy.linalg"} <= imported("cold")
    assert imported("load") == set()
