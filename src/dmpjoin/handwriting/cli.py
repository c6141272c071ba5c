"""``dmpjoin write | letters learn | letters show | demo`` (CLI plug-in, see :mod:`dmpjoin.cli`).

Heavy work (learning, rendering, matplotlib) is imported inside the handlers.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .model import Handwriting

__all__ = ["DEMO_SENTENCE", "register"]

DEMO_SENTENCE = "the quick brown fox jumps over the lazy dog"
DEFAULT_FORMATS = "svg,png,gcode,csv"


def _formats(text: str) -> tuple[str, ...]:
    names = tuple(name.strip().lower() for name in text.split(",") if name.strip())
    if not names:
        raise argparse.ArgumentTypeError("expected comma-separated formats, e.g. svg,png")
    return names


def _figures(hw: Handwriting) -> str:
    from .quality import quality

    q = quality(hw)
    ratio = "n/a" if q.n_junctions == 0 else f"{q.min_junction_ratio:.2f}"
    tempo = sum(not c.isspace() for c in hw.text) / hw.duration
    return (
        f"{hw.duration:.1f} s ({tempo:.2f} letters/s), {q.n_strokes} strokes, "
        f"{q.n_junctions} junctions, min junction-speed ratio {ratio} (lowest within ±10 ms), "
        f"font distance {100 * q.font_distance:.1f} % of the x-height, "
        f"longest speed plateau {1000 * q.longest_plateau:.0f} ms"
    )


def _letters_arg(value: str | None) -> Any:
    if value is None or value == "builtin":
        return None
    return value


def _write_one(
    text: str, outdir: Path, formats: tuple[str, ...], args: argparse.Namespace, **kw: Any
) -> Handwriting:
    from ..render import write_outputs
    from .writer import write

    hw = write(
        text,
        _letters_arg(getattr(args, "letters", None)),
        kw.pop("method", getattr(args, "method", "overlap")),
        kind=kw.pop("kind", getattr(args, "kind", "modified")),
        x_height=args.x_height,
        speed=args.speed,
        tempo=getattr(args, "tempo", None),
        width=args.width,
        line_spacing=getattr(args, "line_spacing", None),
        skip_unknown=getattr(args, "skip_unknown", False),
    )
    paths = write_outputs(hw, outdir, formats)
    for name, path in paths.items():
        print(f"{path}  ({name})")
    print(f"{text!r} ({hw.method}, {hw.kind} DMPs): {_figures(hw)}")
    return hw


def _write(args: argparse.Namespace) -> int:
    _write_one(args.text, Path(args.output), args.format, args)
    return 0


def _demo(args: argparse.Namespace) -> int:
    out = Path(args.output)
    jobs = [
        ("dmp demo", "dmp-demo", {}),
        ("dmp demo", "dmp-demo-simple-original", {"method": "simple", "kind": "original"}),
        (DEMO_SENTENCE, "sentence", {}),
    ]
    for text, folder, options in jobs:
        _write_one(text, out / folder, args.format, args, **options)
    return 0


def _learn(args: argparse.Namespace) -> int:
    from .letters import save_letters
    from .userset import learn_letters

    letters = learn_letters(args.directory, extend=args.extend)
    path = save_letters(letters, args.output)
    print(
        f"{path}: letter set {letters.name!r}, {len(letters.letters)} glyphs "
        f"({''.join(sorted(letters.letters))}), x-height {letters.x_height:g}, "
        f"speed {letters.speed:.1f} units/s"
    )
    return 0


def _show(args: argparse.Namespace) -> int:
    from .sheet import letter_sheet
    from .writer import resolve_letters

    letters = resolve_letters(_letters_arg(args.letters))
    path = letter_sheet(letters, args.output, kind=args.kind, dpi=args.dpi)
    print(f"{path}: {len(letters.letters)} glyphs of {letters.name!r}")
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", required=True, help="output folder (created if missing)")
    p.add_argument(
        "--format",
        type=_formats,
        default=_formats(DEFAULT_FORMATS),
        help=f"comma-separated output formats (default {DEFAULT_FORMATS}); summary.json always",
    )
    p.add_argument("--x-height", type=float, default=10.0, help="x-height in mm (default 10)")
    pace = p.add_mutually_exclusive_group()
    pace.add_argument(
        "--speed",
        type=float,
        default=None,
        help="mean pen-down writing speed in mm/s (default: the set's writing speed, 150)",
    )
    pace.add_argument(
        "--tempo",
        type=float,
        default=None,
        metavar="LETTERS_PER_S",
        help="writing tempo in letters per second, pen-up time included (instead of --speed)",
    )
    p.add_argument("--width", type=float, default=180.0, help="line width in mm (default 180)")


def register(subparsers: Any) -> None:
    """Add ``write``, ``letters`` and ``demo`` to the ``dmpjoin`` command line."""
    p = subparsers.add_parser(
        "write",
        help="write text in cursive handwriting (SVG, PNG, G-code, CSV)",
        description="Write text as joined modified DMPs of the letters of a letter set.",
    )
    p.add_argument("text", help="text to write ('\\n' is not a line break; use a new line)")
    _common(p)
    p.add_argument("--method", choices=("overlap", "simple"), default="overlap")
    p.add_argument(
        "--kind",
        choices=("modified", "original"),
        default="modified",
        help="DMP kind; original needs --method simple (the paper's baseline)",
    )
    p.add_argument("--letters", default=None, help="letter set JSON (default: built-in)")
    p.add_argument("--line-spacing", type=float, default=None, help="mm (default 4 x-heights)")
    p.add_argument(
        "--skip-unknown", action="store_true", help="leave out characters without a glyph"
    )
    p.set_defaults(handler=_write)

    p = subparsers.add_parser(
        "demo",
        help="write 'dmp demo' (overlap and simple joining) and a sentence into OUTDIR",
    )
    _common(p)
    p.set_defaults(handler=_demo)

    letters = subparsers.add_parser("letters", help="learn or show letter sets")
    sub = letters.add_subparsers(dest="letters_command", metavar="ACTION")
    letters.set_defaults(handler=lambda args: _missing_action(letters))
    p = sub.add_parser(
        "learn",
        help="learn a letter set from a folder of demonstrations (see dmpjoin.handwriting.userset)",
    )
    p.add_argument("directory", help="folder with letters.json and <glyph>.<index>.csv files")
    p.add_argument("-o", "--output", required=True, help="letter set JSON to write")
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--extend", dest="extend", action="store_true", default=None, help="add to the built-in set"
    )
    group.add_argument(
        "--no-extend", dest="extend", action="store_false", help="the folder's glyphs only"
    )
    p.set_defaults(handler=_learn)
    p = sub.add_parser("show", help="draw every glyph of a letter set on a PNG sheet")
    p.add_argument("letters", help="letter set JSON, or 'builtin'")
    p.add_argument("-o", "--output", required=True, help="PNG to write")
    p.add_argument("--kind", choices=("modified", "original"), default="modified")
    p.add_argument("--dpi", type=int, default=100)
    p.set_defaults(handler=_show)


def _missing_action(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2
