"""Reaching a Dask cluster (``--cluster ADDRESS``, the optional extra ``pgr[cluster]``): the
accepted addresses, the client of a LocalCluster or of a scheduler, Dask's handshake and every
start-up call under a hard deadline, and the check that every worker runs this client's pgr.
A peer that is not a healthy scheduler ends in one line (:class:`ClusterError`). The work
itself is cut into units and run by :mod:`pgr_cli.cluster`.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Iterator
from typing import Any, NoReturn, Optional

from .cluster_units import ClusterError, versions
from .errors import OptionError


def dask_distributed():
    try:
        import distributed
    except ImportError:
        raise ClusterError("--cluster needs dask.distributed: pip install 'pgr[cluster]'") from None
    logging.getLogger("distributed").setLevel(logging.ERROR)  # the one-line contract on stderr
    return distributed


SCHEMES = ("tcp", "tls", "ws", "wss")  # Dask's transports that reach a scheduler in another process
ADDRESSES = "local:N or a scheduler's tcp://HOST:PORT (or tls://, ws://, wss://), e.g. tcp://scheduler:8786"
CLOSE_TIMEOUT = 2.0  # seconds given to a LocalCluster to close before its worker processes are killed


def check_address(address: str) -> None:
    """OptionError unless ``address`` is ``local:N`` (N 1-1024) or a scheduler address that
    this process can reach: ``SCHEME://HOST:PORT`` (Dask's own parsing) with a scheme of
    :data:`SCHEMES` that this Dask provides, a host and a port 1-65535."""
    from distributed.comm import registry
    from distributed.comm.addressing import parse_address, parse_host_port

    def refuse(what: str) -> NoReturn:
        raise OptionError("--cluster", f"{address!r}: {what}; expected {ADDRESSES}")

    if address.startswith("local:"):
        n = address[len("local:") :]
        if not n.isdigit() or not 1 <= int(n) <= 1024:
            refuse("local:N takes 1 to 1024 worker processes")
        return
    try:
        scheme, location = parse_address(address, strict=True)
    except (ValueError, TypeError):
        refuse("no scheme")
    if scheme not in SCHEMES:
        refuse(
            f"the scheme {scheme + '://'!r} cannot reach a scheduler in another process"
            if scheme in registry.backends
            else f"unknown scheme {scheme + '://'!r}"
        )
    if scheme not in registry.backends:
        refuse(f"this Dask has no {scheme}:// transport")
    try:
        host, port = parse_host_port(location)
    except ValueError as e:
        refuse(f"not HOST:PORT ({' '.join(str(e).split())})")
    if not host:
        refuse("no host")
    if not 1 <= port <= 65535:
        refuse(f"port {port} is not in 1-65535")


@contextlib.contextmanager
def connect(address: str) -> Iterator[Any]:
    """A ``distributed.Client`` of ``address`` (checked by :func:`check_address`): ``local:N``
    starts a LocalCluster of N worker processes (one thread each); else the scheduler at
    ``address`` (e.g. ``tcp://host:8786``), which must complete Dask's handshake within Dask's
    connect timeout (``distributed.comm.timeouts.connect``, e.g.
    ``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=5s``): a peer that is silent, closes, or
    answers anything but Dask's protocol is one ClusterError line."""
    distributed = dask_distributed()
    check_address(address)
    cluster = None
    if address.startswith("local:"):
        # no dashboard; the scheduler's HTTP server on a free port (by default it takes 8787 and
        # warns when another cluster has it)
        cluster = distributed.LocalCluster(
            n_workers=int(address[len("local:") :]),
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            scheduler_kwargs={"dashboard": False},
            silence_logs=logging.ERROR,
        )
        client = distributed.Client(cluster)
    else:
        timeout = connect_timeout()
        handshake(address, timeout)
        # it has just answered: the client's connection, its first request and the scheduler's
        # welcome each within the timeout (Dask bounds the last two, not the connection's handshake)
        client = within(
            2 * timeout + GRACE,
            f"the Dask scheduler {address} did not finish connecting within {2 * timeout:g} s",
            lambda: _client(distributed, address, timeout),
        )
    try:
        yield client
    finally:
        if cluster is None:
            client.close()
        else:
            _close_local(client, cluster)


def _client(distributed: Any, address: str, timeout: float) -> Any:
    try:
        return distributed.Client(address, timeout=timeout)
    except Exception as e:  # it answered the handshake a moment ago: gone since, or not a scheduler
        raise ClusterError(f"the Dask scheduler {address} did not accept this client ({_said(e)})") from None


def _close_local(client: Any, cluster: Any) -> None:
    """Close a LocalCluster within about :data:`CLOSE_TIMEOUT` seconds: its worker processes
    (this process's children) are killed if they are still there by then."""
    import os
    import signal

    pids = [pid for nanny in cluster.workers.values() if isinstance(pid := getattr(nanny, "pid", None), int)]
    try:
        client.close(timeout=CLOSE_TIMEOUT)
        cluster.close(timeout=CLOSE_TIMEOUT)
    except (TimeoutError, OSError, RuntimeError):  # not closed in time: its processes are still there
        for pid in pids:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


GRACE = 0.5  # seconds allowed beyond Dask's connect timeout for a call that must end within it


def _said(e: BaseException) -> str:
    return f"{type(e).__name__}: {' '.join(str(e).split())[:200]}".rstrip(": ")


def handshake(address: str, timeout: float) -> None:
    """Connect to ``address`` and complete Dask's handshake (Dask's ``distributed.comm.connect``,
    with the client's security settings), all within ``timeout`` (+ :data:`GRACE`) seconds;
    ClusterError saying what the peer did otherwise. Dask bounds the TCP connect by the
    timeout but waits for the peer's handshake without one."""
    import asyncio

    from distributed.comm import CommClosedError
    from distributed.comm import connect as dask_connect
    from distributed.security import Security

    async def shake() -> None:
        comm = await dask_connect(address, timeout=timeout, **Security().get_connection_args("client"))
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(shake(), timeout + GRACE))
    except TimeoutError:
        raise ClusterError(
            f"{address} accepted the connection but did not complete Dask's handshake within {timeout:g} s (not a Dask scheduler, or it is stuck)"
        ) from None
    except OSError as e:
        chain = list(_chain(e))  # Dask wraps a refused connection in CommClosedError too
        if not any(isinstance(x, ConnectionRefusedError) for x in chain) and any(
            isinstance(x, (CommClosedError, ConnectionResetError)) for x in chain
        ):  # at once, or at the last retry
            raise ClusterError(f"{address} closed the connection during Dask's handshake (not a Dask scheduler?)") from None
        raise ClusterError(f"the Dask scheduler {address} does not answer within {timeout:g} s ({_said(e)})") from None
    except Exception as e:  # what it sent is not Dask's protocol: a frame too large to allocate, bytes that do not decode, ...
        raise ClusterError(f"{address} does not speak Dask's protocol ({_said(e)[:120]})") from None


def _chain(e: BaseException) -> Iterator[BaseException]:
    """``e`` and the exceptions it was raised from."""
    seen: Optional[BaseException] = e
    for _ in range(16):  # a chain is short; never follow a cycle
        if seen is None:
            return
        yield seen
        seen = seen.__cause__ or seen.__context__


def within(seconds: float, message: str, call: Callable[[], Any]) -> Any:
    """``call()``, or ClusterError(``message``) if it has not returned within ``seconds`` (a
    scheduler that stopped answering: Dask waits for some replies without a timeout). The call
    runs in a daemon thread, left behind if it hangs; Ctrl-C / SIGTERM still stop the wait."""
    import threading

    out: dict[str, Any] = {}

    def run() -> None:
        try:
            out["value"] = call()
        except BaseException as e:  # noqa: BLE001 - raised again in the caller's thread
            out["error"] = e

    t = threading.Thread(target=run, name="pgr-cluster-call", daemon=True)
    t.start()
    t.join(seconds)
    if t.is_alive():
        raise ClusterError(message)
    if "error" in out:
        raise out["error"]
    return out["value"]


def connect_timeout() -> float:
    """Dask's connect timeout (``distributed.comm.timeouts.connect``), seconds."""
    import dask
    from dask.utils import parse_timedelta

    return float(parse_timedelta(dask.config.get("distributed.comm.timeouts.connect")))


def check_workers(client: Any) -> int:
    """The number of workers, after checking that there is one and that every worker runs this
    client's pgr (package and core versions); ClusterError otherwise (also for a scheduler that
    stops answering: each step must end within the connect timeout)."""
    timeout = connect_timeout()
    try:
        within(timeout + GRACE, f"the Dask scheduler did not answer within {timeout:g} s", lambda: client.wait_for_workers(1, timeout=timeout))
    except (TimeoutError, OSError):
        raise ClusterError(f"no Dask worker joined the scheduler within {timeout:g} s") from None
    try:
        found = within(timeout + GRACE, f"the Dask workers did not answer within {timeout:g} s", lambda: client.run(versions))
    except ClusterError:
        raise
    except Exception as e:  # a worker without pgr: ModuleNotFoundError, pickling errors, ...
        raise ClusterError(f"a Dask worker cannot run pgr ({type(e).__name__}: {e}); install the same pgr wheel on every worker") from None
    mine = versions()
    for worker, theirs in sorted(found.items()):
        if tuple(theirs) != mine:
            raise ClusterError(
                f"Dask worker {worker} runs pgr {theirs[0]} (core {theirs[1]}), this client pgr {mine[0]} "
                f"(core {mine[1]}); install the same pgr wheel on every worker"
            )
    return len(found)


def _worker_info(client: Any) -> dict[str, Any]:
    def info() -> dict[str, Any]:
        try:
            return client.scheduler_info(n_workers=-1)["workers"]  # every worker (recent Dask lists 5 by default)
        except TypeError:  # Dask before n_workers: all of them
            return client.scheduler_info()["workers"]

    timeout = connect_timeout()
    return within(timeout + GRACE, f"the Dask scheduler did not answer within {timeout:g} s", info)


def workers(client: Any) -> int:
    return len(_worker_info(client))


def total_threads(client: Any) -> int:
    return sum(w["nthreads"] for w in _worker_info(client).values())
