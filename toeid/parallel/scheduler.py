"""The user's Dask scheduler: its address checked, and its answer awaited for a bounded time.

:func:`check_address` refuses an address ``distributed`` cannot dial (no port, an unknown
scheme such as ``http://``, a broken IPv6 bracket) before anything is started, naming
where the address came from (``scheduler=`` or ``TOEID_SCHEDULER``).

:func:`probe_scheduler` connects once, runs Dask's handshake and asks the peer who it is,
within a bounded time. ``distributed.Client(timeout=...)`` bounds the TCP connect but
not the handshake read that follows it, so a peer that accepts and never answers (a
silent listener, an HTTP server waiting for a request line) would hold the client
forever, and a peer that answers with anything else has its first bytes read as a
message length (``HTTP/1.0`` is 3 EiB). The time is Dask's own connect timeout,
``distributed.comm.timeouts.connect`` (30 s by default;
``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=5s`` sets it from the environment), once for
the connect (Dask retries a refused one until then) and once more for the handshake and
the reply: the whole exchange ends within twice that.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import importlib
from typing import Any

from toeid.errors import ParameterError, ToeidError

__all__ = ["SCHEDULER_ENV", "check_address", "connect_timeout", "probe_scheduler"]

SCHEDULER_ENV = "TOEID_SCHEDULER"

#: Schemes whose location is HOST:PORT.
_HOST_PORT = ("tcp", "tls", "ws", "wss", "ucx")


def _source(address: str, source: str | None) -> str:
    """How a message names the address: ``scheduler='…'`` (the option) or the variable."""
    return f"scheduler={address!r}" if source is None else f"{source}={address!r}"


def check_address(address: str, *, source: str | None = None) -> str:
    """Refuse a scheduler address that Dask cannot dial, before anything starts.

    Args:
        address: ``tcp://host:port`` (a bare ``host:port`` means tcp).
        source: Where the address came from: ``None`` for the ``scheduler`` option, or
            the environment variable's name.

    Returns:
        The address as given.

    Raises:
        ParameterError: Empty, an unknown scheme, no port, a port outside 1–65535.
    """
    where = _source(address, source)
    fix = "give tcp://HOST:PORT, the address `dask scheduler` prints"
    if not address.strip():
        raise ParameterError(f"{where} is empty; {fix}", key="scheduler")
    addressing: Any = importlib.import_module("distributed.comm.addressing")
    registry: Any = importlib.import_module("distributed.comm.registry")
    try:
        scheme, location = addressing.parse_address(address, strict=False)
        registry.get_backend(scheme)
        if scheme in _HOST_PORT:
            host, port = addressing.parse_host_port(location)
            if not isinstance(port, int) or not 0 < port < 65536:
                raise ValueError(f"port {port} is not in 1-65535")
            if not host:
                raise ValueError("no host")
    except (ValueError, TypeError) as err:
        reason = str(err).split(" (known schemes")[0]
        if address.lower().startswith(("http://", "https://")):
            reason += "; a scheduler speaks tcp://, and its dashboard's port is not its own"
        raise ParameterError(
            f"{where} is not a Dask scheduler address ({reason}); {fix}", key="scheduler"
        ) from err
    return address


def connect_timeout() -> float:
    """Dask's connect timeout, ``distributed.comm.timeouts.connect`` [s]."""
    importlib.import_module("distributed")  # its defaults join dask's configuration
    dask: Any = importlib.import_module("dask")
    utils: Any = importlib.import_module("dask.utils")
    return float(utils.parse_timedelta(dask.config.get("distributed.comm.timeouts.connect"), "s"))


async def _identity(address: str, timeout: float) -> dict[str, Any]:
    comm_mod: Any = importlib.import_module("distributed.comm")
    core: Any = importlib.import_module("distributed.core")
    comm = await comm_mod.connect(address, timeout=timeout)
    try:
        reply: Any = await core.send_recv(comm, op="identity")
    finally:
        comm.abort()
    if not isinstance(reply, dict):
        raise ValueError(f"it answered {type(reply).__name__}, not its identity")
    return reply


def _run(address: str, timeout: float) -> dict[str, Any]:
    """The peer's identity, within twice ``timeout`` for the whole exchange."""

    async def bounded() -> dict[str, Any]:
        # Dask's connect ends by itself after ``timeout`` (a refusal retried until then
        # is reported as such); the rest is for the handshake it does not bound.
        return await asyncio.wait_for(_identity(address, timeout), 2 * timeout)

    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return asyncio.run(bounded())
    # Called from inside an event loop (a notebook): run the exchange on a loop of its own.
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, bounded()).result()


def probe_scheduler(address: str, *, timeout: float, source: str | None = None) -> None:
    """Check that a Dask scheduler answers at ``address`` within ``timeout``.

    Args:
        address: A checked address (:func:`check_address`).
        timeout: Dask's connect timeout [s]: the connect gets that long, and the
            exchange as a whole twice that.
        source: Where the address came from (see :func:`check_address`).

    Raises:
        ToeidError: Nothing listens, nothing answers in time, the peer does not speak
            Dask's protocol, or it is not a scheduler (a worker, a nanny).
    """
    where = _source(address, source)
    fix = "start the scheduler (dask scheduler) or fix the address"
    try:
        identity = _run(address, timeout)
    except (TimeoutError, asyncio.TimeoutError) as err:
        raise ToeidError(
            f"{where}: no Dask scheduler answered within {2 * timeout:g} s (twice "
            f"distributed.comm.timeouts.connect, {timeout:g} s); {fix}"
        ) from err
    except OSError as err:  # refused, unreachable, unknown host, closed mid-handshake
        raise ToeidError(f"{where}: cannot reach a Dask scheduler there ({err}); {fix}") from err
    except (ValueError, TypeError, MemoryError, OverflowError, KeyError) as err:
        # A peer that is not Dask: its bytes read as frame lengths or a garbled message.
        raise ToeidError(
            f"{where}: the peer there is not a Dask scheduler (its reply is not Dask's "
            f"protocol: {type(err).__name__}); {fix}"
        ) from err
    kind = identity.get("type")
    if kind != "Scheduler":
        raise ToeidError(
            f"{where}: the Dask server there is a {kind or 'server of unknown type'}, not a "
            f"scheduler; give the scheduler's address"
        )
