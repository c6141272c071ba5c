"""G-code for a pen plotter: a postcard (A6, landscape) on a GRBL machine with a Z-axis pen.

Run: ``python examples/plotter_gcode.py`` (writes ``postcard.gcode``). The machine is
homed at the back-left corner with Y negative towards you (GRBL's negative work space);
its bed is 300 x 200 mm. Every coordinate is checked against the bed before the file is
written, and text that does not fit the card is an error that says by how much.
"""

from __future__ import annotations

import numpy as np

from dmpjoin.handwriting import write
from dmpjoin.render import parse_gcode, write_gcode
from dmpjoin.render.gcode import pen_commands
from dmpjoin.render.page import MachineFrame, default_width, page_size

card = page_size("148x105")  # mm, landscape A6
margin, x_height = 8.0, 6.0
width = default_width(card, margin, x_height)  # the line width that keeps the ink on the card
handwriting = write("greetings from\nthe plotter", x_height=x_height, width=width)

frame = MachineFrame("upper-left", x_axis="right", y_axis="up")  # X0 Y0 at the back-left
up, down = pen_commands("z", z_up=4.0, z_down=0.0, z_feed=600.0)
path = write_gcode(
    handwriting,
    "postcard.gcode",
    page=card,
    margin_mm=margin,
    align="center",
    frame=frame,
    bed=frame.area_from_origin(300.0, 200.0),  # (-0, -200, 300, 0): Y is negative
    pen_up=up,
    pen_down=down,
    start=["$H", "G92 X0 Y0"],  # home, then call that corner 0, 0
    park=(0.0, 0.0),
)
points = np.concatenate(parse_gcode(path.read_text(), pen_up=up, pen_down=down))
print(
    f"{path}: {len(handwriting.strokes)} pen-down strokes, X {points[:, 0].min():.1f}.."
    f"{points[:, 0].max():.1f} mm, Y {points[:, 1].min():.1f}..{points[:, 1].max():.1f} mm"
)
