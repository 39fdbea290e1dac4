"""How the report's checks run: side by side in a pool of threads, or one after the other on
large images (`executor`), each timed (`Timer`)."""

from __future__ import annotations

import time
from concurrent.futures import Future

from .._kernels import ContextPool

__all__ = ["SIDE_BY_SIDE_PIXELS", "InOrder", "Timer", "executor"]


#: Above this many pixels the report's checks run one after the other (bounded memory).
SIDE_BY_SIDE_PIXELS = 1 << 27


def executor(n_pixels: int):
    """Where the checks of an image of `n_pixels` run: side by side in two threads (a
    `ContextPool`: the caller's kernel choice and image hint hold there), except on large images
    where their working memory would add up (one after the other, the peak is that of the
    largest)."""
    return ContextPool(max_workers=2) if n_pixels <= SIDE_BY_SIDE_PIXELS else InOrder()


class InOrder:
    """An executor that runs each task at once, in the calling thread."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, fn, *args, **kwargs):
        f = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as e:  # re-raised by result(), as a pool's future would
            f.set_exception(e)
        return f


class Timer:
    """Calls a function and adds its duration to ``spent[name]`` (thread-safe enough: each
    name is timed by one thread)."""

    def __init__(self, spent: dict):
        self.spent = spent

    def __call__(self, name, fn, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            self.spent[name] = self.spent.get(name, 0.0) + time.perf_counter() - t0

    def add(self, timings: dict) -> None:
        """Add seconds timed elsewhere (the image side's)."""
        for k, v in timings.items():
            self.spent[k] = self.spent.get(k, 0.0) + v
