"""Single-threaded BLAS around the many tiny ``scipy.linalg`` calls of the library.

The matrix exponentials of :mod:`multirate.models.discretize` are of order ``n + m`` (about
ten), where BLAS threads only cost. They also hurt what follows: with the pip wheels,
numpy and scipy each bring their own OpenBLAS, and the idle threads of scipy's pool
keep spinning after a threaded call, competing with numpy's threads for the cores.
Measured on 2 cores: the fine-grid matrix products of a 2000-run simulation took 31 ms
right after an ``expm`` and 15 ms with the ``expm`` run single-threaded.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import cache, wraps
from typing import ParamSpec, TypeVar

from threadpoolctl import ThreadpoolController

__all__ = ["deterministic", "single_threaded_blas"]


@cache
def _controller() -> ThreadpoolController:
    # created on first use, once scipy.linalg (and its BLAS) is loaded
    return ThreadpoolController()


# threadpoolctl saves and restores a process-wide setting: one thread at a time, so
# that concurrent callers cannot restore each other's "one thread" for good
_LOCK = threading.RLock()


@contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Context manager: BLAS calls inside it run on one thread (restored on exit).

    The limit is process-wide while it lasts (a few milliseconds at most here), so
    BLAS work in other threads meanwhile runs single-threaded too.
    """
    with _LOCK, _controller().limit(limits=1, user_api="blas"):
        yield


_P = ParamSpec("_P")
_R = TypeVar("_R")


def deterministic(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run a design function entirely on single-threaded BLAS, under the limit's lock.

    Parameters
    ----------
    fn : callable
        A design function.

    Returns
    -------
    callable
        The same function; its result no longer depends on whether other threads run
        (a threaded BLAS reduction, or another thread's single-thread limit, would change
        the rounding of iterative steps such as the least-norm pole placement by 1e-11).
    """

    @wraps(fn)
    def run(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with single_threaded_blas():
            return fn(*args, **kwargs)

    return run
