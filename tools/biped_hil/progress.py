"""Progress of a long run on stderr, through tqdm: its bar on a terminal,
and elsewhere (a log, CI) the same figures as a plain line every tenth of
the way, so that a log never fills with carriage returns.

The bar's time is the wall clock's: it tells a person how long to wait.
Nothing a session computes reads it.
"""
from __future__ import annotations

import sys
import time

# A plain line's figures, from tqdm's own meter.
_PLAIN = "{desc}: {n_fmt}/{total_fmt}{unit} ({percentage:.0f} %), {elapsed} elapsed, {remaining} left{postfix}"
_BAR = "{desc} {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt}{unit} [{elapsed}<{remaining}{postfix}]"
PLAIN_STEPS = 10


class Progress:
    """n of total done, as a bar or as plain lines; nothing when quiet."""

    def __init__(self, total: float, desc: str, unit: str = "", quiet: bool = False, stream=None):
        self.total, self.desc, self.unit = total, desc, unit
        self.stream = stream if stream is not None else sys.stderr
        self.quiet, self.n, self.postfix = quiet, 0, ""
        self._bar, self._next, self._t0, self._shown = None, 0.0, time.monotonic(), None
        if quiet:
            return
        from tqdm import tqdm
        self._tqdm = tqdm
        if self.stream.isatty():
            self._bar = tqdm(total=total, desc=desc, unit=unit, file=self.stream, bar_format=_BAR,
                             dynamic_ncols=True, leave=True)

    def update_to(self, n: float, postfix: str = "") -> None:
        """n done so far (not an increment), with a few words after the figures."""
        self.n, self.postfix = n, postfix
        if self.quiet:
            return
        if self._bar is not None:
            self._bar.n = n
            self._bar.set_postfix_str(postfix, refresh=False)
            self._bar.refresh()
        elif n >= self._next or n >= self.total:
            self._next = n + self.total / PLAIN_STEPS
            self._line()

    def advance(self, k: float = 1, postfix: str = "") -> None:
        self.update_to(self.n + k, postfix)

    def write(self, line: str) -> None:
        """A message on its own line, the bar kept below it."""
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def _line(self) -> None:
        meter = self._tqdm.format_meter(self.n, self.total, time.monotonic() - self._t0, prefix=self.desc,
                                        unit=self.unit, bar_format=_PLAIN,
                                        postfix=self.postfix or None)
        print(meter, file=self.stream, flush=True)
        self._shown = self.n

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif not self.quiet and self.n != self._shown:
            self._line()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
