"""The summary's reading, done while the session writes: on the core the
session leaves free, the summary's libraries load (numpy, cantools and the
DBC), then truth.csv and bus.log are parsed in pieces of whole lines as
they grow. When the session is over, the rest of each file is read and
the summary finds both parsed: each file read once, most of it before the
session ends."""
from __future__ import annotations

import threading
import time
from pathlib import Path

CHUNK = 1 << 20        # parse once this much is in: a few large pieces, not many small ones
POLL_S = 0.005         # wall time between looks at a growing file (the harness waiting, not simulated time)


class _Tail:
    """One growing file, fed to `feed` a piece of whole lines at a time."""

    def __init__(self, path: Path, feed):
        self.path, self.feed, self.file, self.rest = path, feed, None, b""

    def step(self, final: bool) -> None:
        if self.file is None:
            if not self.path.exists():
                return
            self.file = open(self.path, "rb")
        self.rest += self.file.read()
        cut = len(self.rest) if final else self.rest.rfind(b"\n") + 1
        if cut and (final or cut >= CHUNK):
            self.feed(self.rest[:cut])
            self.rest = self.rest[cut:]

    def close(self) -> None:
        if self.file is not None:
            self.file.close()


class Prefetch(threading.Thread):
    """Start it once the output folder holds no stale files; `result()` after
    the session's programs have exited."""

    def __init__(self, out: Path, enabled: bool = True):
        super().__init__(daemon=True, name="summary-prefetch")
        self.out, self.done, self.enabled = out, threading.Event(), enabled
        self.truth = self.record = None

    def run(self) -> None:
        tails = []
        if not self.enabled:        # the summary reads the files itself, after the session
            return
        try:
            from ..bus import busload, candump  # noqa: F401  (the summary's libraries, loaded here)
            from ..judge import gait_metrics
            truth, bus = gait_metrics.TruthReader(gait_metrics.SUMMARY_COLUMNS), candump.Reader()
            tails = [_Tail(self.out / "truth.csv", truth.feed), _Tail(self.out / "bus.log", bus.feed)]
            while True:
                final = self.done.is_set()
                for tail in tails:
                    tail.step(final)
                if final:
                    break
                time.sleep(POLL_S)
            self.truth = truth.array() if tails[0].file is not None else None
            self.record = bus.record() if tails[1].file is not None else None
        except Exception:          # the summary reads the files itself, and meets the error there
            self.truth = self.record = None
        finally:
            for tail in tails:
                tail.close()

    def result(self):
        """(truth array, candump.Record), each None where it must be read afresh."""
        self.done.set()
        self.join()
        return self.truth, self.record
