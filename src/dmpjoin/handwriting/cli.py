"""``dmpjoin write | letters learn | letters show | demo`` (CLI plug-in, see :mod:`dmpjoin.cli`).

Heavy work (learning, rendering, matplotlib) is imported inside the handlers.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..penpath import Handwriting
    from ..render import PreparedOutputs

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
    return (
        f"{hw.duration:.1f} s ({q.letters_per_second:.2f} letters/s), {q.n_strokes} strokes, "
        f"{q.n_junctions} junctions, min junction-speed ratio {ratio} (lowest within ±10 ms), "
        f"font distance {100 * q.font_distance:.1f} % of the x-height, "
        f"longest speed plateau {1000 * q.longest_plateau:.0f} ms"
    )


def _letters_arg(value: str | None) -> Any:
    if value is None or value == "builtin":
        return None
    return value


def _size(text: str) -> tuple[float, ...]:
    """``WxH`` or ``XMIN,YMIN,XMAX,YMAX`` (mm) for ``--bed``."""
    try:
        if "x" in text.lower():
            return tuple(float(v) for v in text.lower().split("x"))
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT or XMIN,YMIN,XMAX,YMAX in mm, got {text!r}"
        ) from None


def _plotter_options(args: argparse.Namespace) -> tuple[dict[str, Any], float | None]:
    """Keyword options of the SVG, G-code and PNG writers; the default line width (mm)."""
    from ..errors import InvalidParameterError
    from ..render.gcode import pen_commands
    from ..render.page import MachineFrame, default_width, page_size

    page = page_size(args.page)
    frame = MachineFrame(args.origin, args.x_axis, args.y_axis)
    up, down = pen_commands(args.pen, servo=args.servo, z_up=args.z_up, z_down=args.z_down)
    bed = None
    if args.bed is not None:
        if len(args.bed) == 2:
            bed = frame.area_from_origin(*args.bed)
        elif len(args.bed) == 4:
            bed = args.bed
        else:
            raise InvalidParameterError(
                f"--bed takes WIDTHxHEIGHT or XMIN,YMIN,XMAX,YMAX, got {len(args.bed)} numbers"
            )
    placement = {"page": page, "margin_mm": args.margin, "align": args.align}
    gcode = {
        **placement,
        "frame": frame,
        "bed": bed,
        "pen_up": args.pen_up if args.pen_up is not None else up,
        "pen_down": args.pen_down if args.pen_down is not None else down,
        "flavor": args.flavor,
        "dwell_s": args.dwell,
        "feed_scale": args.feed_scale,
        "feed_max": args.feed_max,
        "tolerance_mm": args.tolerance,
        "start": [line for line in args.start_gcode if line],
        "end": ["M2"] if args.end_gcode is None else [line for line in args.end_gcode if line],
    }
    options = {
        "svg": {**placement, "tolerance_mm": args.tolerance},
        "gcode": gcode,
        "png": {"travel": args.travel},
    }
    return options, default_width(page, args.margin, args.x_height)


def _prepare(
    text: str, formats: tuple[str, ...], args: argparse.Namespace, **kw: Any
) -> PreparedOutputs:
    """Write ``text`` in memory and check every chosen output; no file yet.

    :func:`~dmpjoin.render.prepare_outputs` builds the SVG and G-code (page, bed,
    margins, pen commands) and refuses unknown formats, so a refused option leaves no
    partial output behind.
    """
    from ..render import prepare_outputs
    from ..render.page import check_width
    from .writer import write

    options, fitting = _plotter_options(args)
    width = args.width if args.width is not None else (fitting or 180.0)
    hw = write(
        text,
        _letters_arg(getattr(args, "letters", None)),
        kw.pop("method", getattr(args, "method", "overlap")),
        kind=kw.pop("kind", getattr(args, "kind", "modified")),
        x_height=args.x_height,
        speed=args.speed,
        tempo=getattr(args, "tempo", None),
        width=width,
        line_spacing=getattr(args, "line_spacing", None),
        skip_unknown=getattr(args, "skip_unknown", False),
        variation=getattr(args, "variation", 0.0),
        seed=getattr(args, "seed", None),
    )
    check_width(hw, width)
    chosen = {name: value for name, value in options.items() if name in formats}
    return prepare_outputs(hw, formats, **chosen)


def _emit(text: str, prepared: PreparedOutputs, outdir: Path) -> None:
    for name, path in prepared.write(outdir).items():
        print(f"{path}  ({name})")
    hw = prepared.hw
    print(f"{text!r} ({hw.method}, {hw.kind} DMPs): {_figures(hw)}")


def _check_folder(output: str) -> Path:
    """The output folder ``-o``: refused early if it names an existing file."""
    folder = Path(output)
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(
            f"{output} is a file; -o names the folder the outputs are written into"
        )
    return folder


def _write(args: argparse.Namespace) -> int:
    _check_folder(args.output)
    _emit(args.text, _prepare(args.text, args.format, args), Path(args.output))
    return 0


def _demo(args: argparse.Namespace) -> int:
    out = _check_folder(args.output)
    jobs = [
        ("dmp demo", "dmp-demo", {}),
        ("dmp demo", "dmp-demo-simple-original", {"method": "simple", "kind": "original"}),
        (DEMO_SENTENCE, "sentence", {}),
    ]
    # every job is written and checked before the first file, so a refused option
    # (a bed, a page) leaves none of the three folders half written
    prepared = [
        (text, folder, _prepare(text, args.format, args, **kw)) for text, folder, kw in jobs
    ]
    for text, folder, outputs in prepared:
        _emit(text, outputs, out / folder)
    return 0


def _learn(args: argparse.Namespace) -> int:
    from .letterformat import save_letters
    from .userset import learn_report
    from .writer import writing_rate

    # every form is checked (learncheck); a failing one refuses its glyph, and without
    # --skip-invalid nothing is written
    letters, report = learn_report(args.directory, extend=args.extend, strict=not args.skip_invalid)
    for item in report.refused:
        where = item.file or f"glyph {item.glyph}"
        print(f"dmpjoin: skipped {where}: {item.problem}", file=sys.stderr)
    path = save_letters(letters, args.output)
    print(
        f"{path}: letter set {letters.name!r}, {len(letters.letters)} glyphs "
        f"({''.join(sorted(letters.letters))}), x-height {letters.x_height:g}, "
        f"speed {letters.speed:.1f} units/s, written at {writing_rate(letters):.2f} x-heights/s"
    )
    for line in report.lines():
        print(f"  {line}")
    return 0


def _check_set(args: argparse.Namespace) -> int:
    import json

    from .._atomic import atomic_write_text
    from .._strict import read_text
    from .legibility import check
    from .userset import learn_letters
    from .writer import resolve_letters

    source = Path(args.letters)
    if source.is_dir():
        letters = learn_letters(source)
    else:
        letters = resolve_letters(_letters_arg(args.letters))
    words = read_text(args.words, "word list").split() if args.words else None
    report = check(letters, words)
    print(report.format())
    if args.json:
        text = json.dumps(report.to_dict(), indent=1, allow_nan=False, default=float)
        atomic_write_text(args.json, text + "\n")
        print(f"{args.json}: the full report")
    return 0


def _show(args: argparse.Namespace) -> int:
    from ..errors import InvalidParameterError
    from .sheet import letter_sheet
    from .writer import resolve_letters

    if Path(args.output).suffix.lower() != ".png":
        raise InvalidParameterError(
            f"letters show draws a PNG: use a name ending in .png, got {args.output!r}"
        )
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
        help="mean pen-down writing speed in mm/s (default: the set's own tempo in x-heights/s "
        "times --x-height; built-in: 150 at 10 mm)",
    )
    pace.add_argument(
        "--tempo",
        type=float,
        default=None,
        metavar="LETTERS_PER_S",
        help="writing tempo in letters per second, pen-up time included (instead of --speed)",
    )
    p.add_argument(
        "--width",
        type=float,
        default=None,
        help="line width in mm (default: the page inside its margins less one x-height; "
        "180 with --page fit)",
    )
    _plotter(p)


def _plotter(p: argparse.ArgumentParser) -> None:
    """Page, machine and pen options of the SVG, G-code and PNG outputs."""
    from ..render.gcode import FLAVORS, PEN_STYLES
    from ..render.page import ALIGNMENTS, CORNERS

    g = p.add_argument_group("page (SVG and G-code)")
    g.add_argument(
        "--page",
        default="a4",
        help="a3, a4 (default), a5, a6, letter, legal, WIDTHxHEIGHT in mm, or fit (the text's "
        "box plus margins)",
    )
    g.add_argument("--margin", type=float, default=10.0, help="mm on every side (default 10)")
    g.add_argument("--align", choices=ALIGNMENTS, default="top-left", help="default top-left")
    g.add_argument(
        "--tolerance",
        type=float,
        default=0.01,
        help="simplification tolerance in mm of SVG and G-code paths (default 0.01; 0 keeps "
        "every sample); path.csv is always full rate",
    )
    g = p.add_argument_group("plotter (G-code)")
    g.add_argument("--origin", choices=CORNERS, default="lower-left", help="page corner at X0 Y0")
    g.add_argument("--x-axis", choices=("right", "left"), default=None, help="default: inwards")
    g.add_argument("--y-axis", choices=("up", "down"), default=None, help="default: inwards")
    g.add_argument(
        "--bed",
        type=_size,
        default=None,
        help="machine area, WIDTHxHEIGHT from the origin into the page or XMIN,YMIN,XMAX,YMAX "
        "(default: the page); every coordinate must lie in it",
    )
    g.add_argument(
        "--pen", choices=PEN_STYLES, default="servo", help="servo: M3 S../M5; z: Z moves"
    )
    g.add_argument("--servo", type=float, default=1000.0, help="S value of pen down (default 1000)")
    g.add_argument("--z-up", type=float, default=5.0, help="Z of pen up, mm (default 5)")
    g.add_argument("--z-down", type=float, default=0.0, help="Z of pen down, mm (default 0)")
    g.add_argument("--pen-up", default=None, help="custom pen-up command (one line)")
    g.add_argument("--pen-down", default=None, help="custom pen-down command (one line)")
    g.add_argument(
        "--flavor", choices=FLAVORS, default="grbl", help="dwell G4 P in s (grbl) or ms (marlin)"
    )
    g.add_argument("--dwell", type=float, default=0.15, help="s after each pen move (0.15)")
    g.add_argument(
        "--feed-scale", type=float, default=1.0, help="multiply the handwriting's feed (default 1)"
    )
    g.add_argument("--feed-max", type=float, default=6000.0, help="mm/min (default 6000)")
    g.add_argument(
        "--start-gcode",
        action="append",
        default=[],
        metavar="LINE",
        help="a line after the set-up, e.g. '$H' (repeat for several)",
    )
    g.add_argument(
        "--end-gcode",
        action="append",
        default=None,
        metavar="LINE",
        help="a line of the end block (repeat; default M2; '' for none)",
    )
    g = p.add_argument_group("plot (PNG)")
    g.add_argument("--travel", action="store_true", help="draw the pen-up travel, faint")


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
    p.add_argument(
        "--variation",
        type=float,
        default=0.0,
        help="draw each letter from its glyph's distribution (letter sets learned from "
        "several samples), in standard deviations (default 0: the mean)",
    )
    p.add_argument("--seed", type=int, default=None, help="seed of --variation's draws")
    p.set_defaults(handler=_write)

    p = subparsers.add_parser(
        "demo",
        help="write 'dmp demo' (overlap and simple joining) and a sentence into OUTDIR",
    )
    _common(p)
    p.set_defaults(handler=_demo)

    letters = subparsers.add_parser("letters", help="learn, check or show letter sets")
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
    p.add_argument(
        "--skip-invalid",
        action="store_true",
        help="learn every glyph that can be learned and list the refused ones on stderr "
        "(as the studio's Learn does) instead of failing on the first",
    )
    p.set_defaults(handler=_learn)
    p = sub.add_parser(
        "check",
        help="write words from a letter set's own letters and measure their legibility",
        description="Write words from the set's letters and report the letters that lose "
        "their shape, neighbours drawn on each other, seam accelerations, junction speeds "
        "and the tempo (dmpjoin.handwriting.legibility), with the worst letters and pairs "
        "to record again.",
    )
    p.add_argument("letters", help="letter set JSON, a letter folder, or 'builtin'")
    p.add_argument(
        "--words", default=None, help="text file of words to write (default: common words)"
    )
    p.add_argument("--json", default=None, help="also write the full report as JSON here")
    p.set_defaults(handler=_check_set)
    p = sub.add_parser("show", help="draw every glyph of a letter set on a PNG sheet")
    p.add_argument("letters", help="letter set JSON, or 'builtin'")
    p.add_argument("-o", "--output", required=True, help="PNG to write")
    p.add_argument("--kind", choices=("modified", "original"), default="modified")
    p.add_argument("--dpi", type=int, default=100)
    p.set_defaults(handler=_show)


def _missing_action(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2
