"""The commands the README and the guides show run, and print what the text says they print.

Convention: a fenced ```` ```console ```` block is runnable. Its lines that start with ``$ `` are
commands (a line ending in ``\\`` continues on the next); the lines below a command are the
output the text shows. Every other block (```` ```sh ````, ```` ```text ````) is not run: long
runs, installs and clusters go there.

The blocks of one page run in order, in one temporary folder holding a copy of the repository's
``grasps/`` (so a block may use the files an earlier block wrote), with ``pgr`` from this
environment on PATH and ``PGR_REFERENCE_DATA`` set to the reference data (pages whose commands
use it are skipped when the data is absent). Each command must exit 0, and the numbers of the
shown output must appear, in order, among the numbers of the real output: a shown output may
leave lines out (``…``), but every figure it quotes is checked. Timings are not compared:
numbers followed by a time unit (``0.20 s``, ``12 ms``) and the cells of table columns headed
``seconds`` or ``time %`` are left out on both sides.

``python tests/test_doc_commands.py PAGE`` prints each command of PAGE with its real output, in
the page's format (to update a page after an intended change).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs" / "guides").glob("*.md"))]
DATA_VAR = "$PGR_REFERENCE_DATA"

FENCE = re.compile(r"^```console\n(.*?)^```$", re.S | re.M)
NUMBER = re.compile(r"(?<![\w.])[-−]?\d[\d,]*(?:\.\d+)?(?:e[-+]?\d+)?(?![\w])")
TIMING = re.compile(r"(?<![\w.])[-−]?\d[\d,]*(?:\.\d+)?(?:e[-+]?\d+)?\s?(?:s|ms|µs|min)\b")
TIMING_HEADERS = re.compile(r"^(seconds|time %|.* s)$")


@dataclass
class Command:
    line: str
    shown: list[str] = field(default_factory=list)


def commands(page: Path) -> list[Command]:
    """The commands of the page's console blocks, in order, with the output each shows."""
    out: list[Command] = []
    for block in FENCE.findall(page.read_text()):
        lines = block.splitlines()
        i = 0
        while i < len(lines):
            line = lines[i]
            if line.startswith("$ "):
                cmd = line[2:]
                while cmd.endswith("\\") and i + 1 < len(lines):
                    i += 1
                    cmd = cmd[:-1] + " " + lines[i].lstrip("> ").strip()
                out.append(Command(cmd))
            elif out:
                out[-1].shown.append(line)
            i += 1
    return out


def _drop_timing_cells(lines: list[str]) -> list[str]:
    """Blank the cells of box-drawn table columns headed 'seconds' or 'time %' (rich tables:
    the header row is split by ┃, the body rows by │ at the same places)."""
    kept, drop = [], set()
    for line in lines:
        if "┃" in line:
            drop = {k for k, c in enumerate(line.split("┃")) if TIMING_HEADERS.match(c.strip())}
        elif "│" in line and drop:
            line = "│".join("" if k in drop else c for k, c in enumerate(line.split("│")))
        elif line.strip() not in ("…", "...") and not any(ch in line for ch in "━─┏┡├└"):
            drop = set()  # a line outside a table (an elision keeps the table's columns)
        kept.append(line)
    return kept


def figures(lines: list[str]) -> list[str]:
    """The numbers of some output, timings left out."""
    text = "\n".join(_drop_timing_cells(lines))
    return NUMBER.findall(TIMING.sub(" ", text))


def _subsequence(want: list[str], got: list[str]) -> tuple[bool, str]:
    it = iter(got)
    for k, w in enumerate(want):
        if not any(g == w for g in it):
            return False, f"figure {w!r} (number {k + 1} of the shown output) not found in order"
    return True, ""


def _workdir(tmp: Path) -> Path:
    shutil.copytree(REPO / "grasps", tmp / "grasps")
    return tmp


def _env(data: Path | None) -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env["PYTHONUNBUFFERED"] = "1"
    env.pop("PGR_INJECT_PANIC", None)
    if data is not None:
        env["PGR_REFERENCE_DATA"] = str(data)
    return env


def run(cmd: Command, cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["bash", "-c", cmd.line], cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)


def _data() -> Path | None:
    env = os.environ.get("PGR_REFERENCE_DATA")
    if env:
        return Path(env)
    default = REPO.parent / "shared" / "data" / "syngrasp-vizzy"
    return default if default.is_dir() else None


def test_the_pages_have_runnable_blocks() -> None:
    """The README's quick start is runnable, and so are the guides that run quick commands."""
    runnable = {p.name: commands(p) for p in PAGES}
    assert runnable["README.md"] and all(c.shown for c in runnable["README.md"])
    assert sum(bool(v) for v in runnable.values()) >= 6, runnable.keys()


@pytest.mark.parametrize("page", [p for p in PAGES if commands(p)], ids=lambda p: str(p.relative_to(REPO)))
def test_the_commands_of_the_page_print_what_it_shows(page: Path, tmp_path: Path) -> None:
    cmds = commands(page)
    data = _data()
    if data is None and any(DATA_VAR in c.line for c in cmds):
        if os.environ.get("PGR_REFERENCE_DATA"):
            pytest.fail(f"PGR_REFERENCE_DATA={data} is not a folder")
        pytest.skip("reference data not found (set PGR_REFERENCE_DATA)")
    cwd, env = _workdir(tmp_path), _env(data)
    for cmd in cmds:
        proc = run(cmd, cwd, env)
        assert proc.returncode == 0, f"{page.name}: `{cmd.line}` exited {proc.returncode}:\n{proc.stdout}"
        ok, why = _subsequence(figures(cmd.shown), figures(proc.stdout.splitlines()))
        assert ok, f"{page.name}: `{cmd.line}`: {why}\n--- shown:\n" + "\n".join(cmd.shown) + "\n--- printed:\n" + proc.stdout


def test_figures_leave_timings_out() -> None:
    shown = [
        "PGR summary (0.20 s wall)",
        "┃ heuristic ┃ grasps ┃ mean PGR ┃ seconds ┃ time % ┃",
        "│ bf        │      7 │    2.473 │   0.007 │ 35.76 │",
        "wrote 56 cells to grid.parquet (0.5 s), PosVar 6.708 mm, 1,594,323 combinations, grasp 4cp01",
    ]
    assert figures(shown) == ["7", "2.473", "56", "6.708", "1,594,323"]


if __name__ == "__main__":  # print each command of a page with its real output
    import tempfile

    target = Path(sys.argv[1]).resolve()
    with tempfile.TemporaryDirectory() as tmp:
        cwd, env = _workdir(Path(tmp)), _env(_data())
        for cmd in commands(target):
            t = time.perf_counter()
            proc = run(cmd, cwd, env)
            print(f"$ {cmd.line}\n{proc.stdout.rstrip()}")
            print(f"# exit {proc.returncode}, {time.perf_counter() - t:.1f} s", file=sys.stderr)
