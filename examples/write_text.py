"""Write a line of cursive with joined primitives; save SVG, G-code, PNG and CSV.

Run: ``python examples/write_text.py`` (writes into ``handwriting/``).
"""

from __future__ import annotations

from dmpjoin.handwriting import write
from dmpjoin.render import summary, write_outputs

handwriting = write("hello world", x_height=8.0)  # mm; letters learned once, then cached
paths = write_outputs(handwriting, "handwriting", formats=("svg", "gcode", "png", "csv"))
totals = summary(handwriting)
print(
    f"{totals['n_strokes']} pen-down strokes, {totals['n_junctions']} junctions, "
    f"slowest junction at {totals['min_junction_speed_ratio']:.2f} of its stroke's median speed"
)
for name, path in paths.items():
    print(f"{name:8s} {path}")
