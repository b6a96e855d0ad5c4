"""The values of ``pgr``'s command-line options: numbers, counts and budgets parsed as the
commands take them, and the Dask client of ``--cluster`` (:mod:`pgr_cli.cli` defines the
commands)."""

from __future__ import annotations

import contextlib

import typer


def parse_numbers(value: str, option: str) -> list[float]:
    """``"1,2,-3.5"`` → [1, 2, -3.5] (OptionError naming the option otherwise)."""
    from .errors import OptionError

    try:
        return [float(v) for v in value.split(",")]
    except ValueError:
        raise OptionError(option, f"comma-separated numbers, got {value!r}") from None


CLUSTER_HELP = "run on a Dask cluster: local:N (a LocalCluster of N worker processes) or a scheduler's address tcp://HOST:PORT (also tls://, ws://, wss://)"


@contextlib.contextmanager
def cluster_client(address: str | None):
    """The Dask client of ``--cluster`` (None without it: dask is not imported)."""
    if address is None:
        yield None
        return
    from .cluster_client import connect

    with connect(address) as client:
        yield client


def parse_count(value: str | int) -> int:
    """A positive integer, also written as ``2e7`` or ``20_000_000``."""
    if isinstance(value, int):
        return value
    try:
        number = float(str(value).replace("_", ""))
    except ValueError:
        raise typer.BadParameter(f"{value!r} is not a number") from None
    if not number.is_integer() or number < 1:
        raise typer.BadParameter(f"{value!r} is not a positive integer")
    return int(number)


def parse_budget(value: str, flag: str = "--budget") -> int | float:
    """``--budget`` (or ``flag``, which takes the same forms): a fraction of BF's combinations
    when written with a point or a percent sign (``0.05``, ``5%``), else a number of
    combinations (``1000``, ``1e6``)."""
    from .errors import OptionError

    text = value.strip().replace("_", "")
    try:
        if text.endswith("%"):
            return float(text[:-1]) / 100
        if "." in text:
            return float(text)
        number = float(text)
    except ValueError:
        raise OptionError(flag, f"a number of combinations (1000, 1e6) or a fraction of BF's (0.05, 5%), got {value!r}") from None
    if not number.is_integer():
        raise OptionError(flag, f"a number of combinations must be an integer, got {value!r}")
    return int(number)


DEFAULT_COVERAGE = 0.95  # pgr learn --coverage


def learn_target(coverage: float | None, budget: float | None) -> float:
    """``pgr learn``'s coverage target: ``--coverage`` (default DEFAULT_COVERAGE), which
    ``--budget`` replaces, so the two are refused together (OptionError)."""
    from .errors import OptionError

    if coverage is not None and budget is not None:
        raise OptionError("--coverage", "give --coverage (a coverage target) or --budget (a cost limit), not both")
    if coverage is None:
        return DEFAULT_COVERAGE
    if not 0 < coverage <= 1:
        raise OptionError("--coverage", f"must be in (0, 1], got {coverage}")
    return coverage
