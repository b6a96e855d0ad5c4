"""``pgr hand show``: a hand file's fingers, motors, S, joint limits and fingertips at given motor
values, and optionally a 3D picture of the hand."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

from . import core
from .cliopts import parse_numbers
from .console import hand_summary, stdout_console
from .errors import OptionError
from .handfile import load_hand
from .paths import PathLike, check_output


def show_hand(hand_file: Path, motors: Optional[str], plot: Optional[Path]) -> None:
    """Print the hand of `hand_file` at `motors` (comma-separated; default zeros) and draw it
    into `plot` when given."""
    hand = load_hand(hand_file)
    names = hand.motor_names()
    values = parse_numbers(motors, "--motors") if motors is not None else [0.0] * len(names)
    if len(values) != len(names):
        raise OptionError("--motors", f"{len(values)} values for the {len(names)} motors ({', '.join(names)})")
    if plot is not None:
        inputs: dict[PathLike, str] = {os.fspath(hand_file): "the hand file"}
        if hand.is_tree:
            inputs[hand.model_path()] = f"the {hand.model_kind} file"
        check_output(plot, inputs, "--plot")
    with core.errors_at(core.Options(default="--motors")):
        info = core.hand_info(hand.core(), values)
    console = stdout_console()
    for line in hand_summary(hand, info, values):
        console.print(line, markup=False, highlight=False)
    if plot is not None:
        from .pictures import hand_picture

        hand_picture(hand.finger_names(), info, f"{hand.name} at motors ({', '.join(f'{v:g}' for v in values)})", os.fspath(plot))
        console.print(f"wrote {plot}", markup=False, highlight=False)
