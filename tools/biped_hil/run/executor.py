"""Many independent in-process sessions at once: on a local process pool,
or on a Dask distributed cluster given its scheduler's address.

Either way the same module-level function runs on the other side, so it
must be importable there (a Dask worker started from this repository's
.venv) and must find the binary itself: paths.INPROC_BIN is resolved where
the task runs (the worker's own checkout, or BIPED_HIL_INPROC), never sent
from the client. docs/campaign.md, "On a cluster".
"""
from __future__ import annotations

import os
import re
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as local_as_completed
from typing import Callable, Iterable, Iterator

# A refused or silent address must come back within the CLI's ~10 s.
CONNECT_TIMEOUT_S = 5.0
ADDRESS_RE = re.compile(r"^tcp://[^\s/:]+:\d{1,5}$")


class SchedulerError(RuntimeError):
    """The Dask scheduler cannot be reached (or Dask is not installed)."""


class TaskError(RuntimeError):
    """A task raised; the message says what, in one line, and `index` which call it was."""

    def __init__(self, message: str, index: int):
        super().__init__(message)
        self.index = index


def check_address(address: str) -> str | None:
    """Why `address` is not a scheduler address, or None."""
    if not ADDRESS_RE.match(address):
        return f"--scheduler {address}: needs tcp://HOST:PORT"
    return None


def _connect(address: str, timeout_s: float):
    try:
        import distributed
    except ImportError:
        raise SchedulerError("--scheduler needs the 'distributed' package "
                             "(.venv/bin/pip install -r tools/requirements.txt)") from None
    try:
        return distributed.Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError) as e:
        reason = " ".join(str(e).split()) or type(e).__name__
        raise SchedulerError(f"cannot reach the Dask scheduler at {address} ({reason})") from None


def _one_line(e: BaseException) -> str:
    text = " ".join(str(e).split())
    return text if isinstance(e, RuntimeError) and text else f"{type(e).__name__}: {text}"


class Pool:
    """`with Pool(jobs, scheduler) as pool: for i, result in pool.run(fn, calls): ...`

    Leaving the block by an exception (a failed task, Ctrl-C) cancels what
    is still queued instead of running the rest first; the sessions already
    running end by themselves.
    """

    def __init__(self, jobs: int = 0, scheduler: str | None = None,
                 connect_timeout_s: float = CONNECT_TIMEOUT_S):
        self.scheduler = scheduler
        self._futures: dict = {}
        if scheduler is None:
            self.jobs = jobs or os.cpu_count() or 1
            self._local = ProcessPoolExecutor(max_workers=self.jobs)
            self._client = None
        else:
            self._client = _connect(scheduler, connect_timeout_s)
            self._local = None
            self.jobs = sum(self._client.nthreads().values())

    def describe(self) -> str:
        if self._client is None:
            return f"a local pool of {self.jobs}"
        workers = len(self._client.nthreads())
        if workers == 0:
            return f"the Dask cluster at {self.scheduler} (no workers yet: the sessions wait for one)"
        return f"the Dask cluster at {self.scheduler} ({workers} workers, {self.jobs} threads)"

    def run(self, fn: Callable, calls: Iterable[tuple]) -> Iterator[tuple[int, object]]:
        """fn(*call) for every call; yields (index of the call, result) as each finishes."""
        # Filled as submitted, so a Ctrl-C while submitting still cancels what went out.
        self._futures = futs = {}
        submit = self._local.submit if self._client is None else self._client.submit
        # pure=False: on Dask, identical calls are separate sessions, not one shared result.
        extra = {} if self._client is None else {"pure": False}
        for i, c in enumerate(calls):
            futs[submit(fn, *c, **extra)] = i
        if self._client is None:
            done = local_as_completed(futs)
        else:
            import distributed
            done = distributed.as_completed(list(futs), loop=self._client.loop)
        for fut in done:
            try:
                result = fut.result()
            except Exception as e:
                raise TaskError(_one_line(e), futs[fut]) from e
            yield futs[fut], result

    def close(self, cancel: bool = False) -> None:
        if self._local is not None:
            self._local.shutdown(wait=not cancel, cancel_futures=cancel)
        elif self._client is not None:
            if cancel and self._futures:
                self._client.cancel(list(self._futures), force=True)
            self._client.close()
        self._futures = {}

    def __enter__(self) -> "Pool":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(cancel=exc_type is not None)
