"""The ``pgr`` program (``python -m pgr_cli`` too).

The signal handlers go in before anything heavy is imported (numpy, pyarrow, typer take a few
tenths of a second), so Ctrl-C or SIGTERM at any moment of the start-up gives the one line and
exit code 130 / 143 of docs/reference/exit-codes.md, never a traceback.
"""

import sys

from .errors import Stopped, catch_stop_signals, report_stop


def main() -> None:
    catch_stop_signals()
    try:
        from .cli import run

        code = run()
    except (Stopped, KeyboardInterrupt) as e:
        code = report_stop(e)
    sys.exit(code)


if __name__ == "__main__":
    main()
