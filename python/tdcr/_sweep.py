"""Parameter sweeps over any ``concurrent.futures.Executor`` (exposed as ``tdcr.sweep``).

No scheduler here: :func:`sweep` only calls ``executor.submit`` and
``concurrent.futures.as_completed``, so a ``ThreadPoolExecutor``, a ``ProcessPoolExecutor``,
a Dask ``Client.get_executor()`` or any other object with the standard interface runs it.
See docs/sweeps.md.
"""

from __future__ import annotations

import concurrent.futures as cf
from typing import Any, Callable, Iterable, List, Optional, Sequence, TypeVar

__all__ = ["sweep"]

P = TypeVar("P")
R = TypeVar("R")


def _run_chunk(func: Callable[[Any], Any], chunk: Sequence[Any]) -> List[Any]:
    # module level so that it pickles by reference on every executor
    return [func(p) for p in chunk]


def sweep(
    func: Callable[[P], R],
    params: Iterable[P],
    executor: Optional[cf.Executor] = None,
    chunksize: int = 1,
    progress: bool = True,
) -> List[R]:
    """``[func(p) for p in params]``, optionally on an executor, with a progress bar.

    Args:
        func: called once per parameter set. With a process or cluster executor it and its
            arguments and results must pickle (``tdcr.Robot``, ``Segment``, ``IkResult``,
            ``WorkspaceResult`` do); define it at module level, or use
            ``functools.partial`` of a module-level function.
        params: the parameter sets, in order.
        executor: a ``concurrent.futures.Executor``; ``None`` runs serially in this process.
            The executor is used, never shut down.
        chunksize: parameter sets per submitted task (≥ 1). Larger chunks amortise the
            per-task overhead of process pools and clusters.
        progress: show a tqdm progress bar (counts parameter sets; needs ``tqdm``).

    Returns:
        The results in the order of ``params``, whatever order the tasks finish in.

    Raises:
        Exception: the first exception raised by ``func`` (remaining tasks are cancelled
            where the executor allows it).
    """
    if not isinstance(chunksize, int) or isinstance(chunksize, bool) or chunksize < 1:
        raise ValueError(f"chunksize: must be a positive integer, got {chunksize!r}")
    items = list(params)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(items), desc="sweep", unit="run")
    try:
        if executor is None:
            out: List[R] = []
            for p in items:
                out.append(func(p))
                if bar is not None:
                    bar.update(1)
            return out
        chunks = [items[i : i + chunksize] for i in range(0, len(items), chunksize)]
        futures = {executor.submit(_run_chunk, func, c): k for k, c in enumerate(chunks)}
        results: List[Optional[List[R]]] = [None] * len(chunks)
        try:
            for f in cf.as_completed(futures):
                k = futures[f]
                results[k] = f.result()
                if bar is not None:
                    bar.update(len(chunks[k]))
        except BaseException:
            for f in futures:
                f.cancel()
            raise
        return [r for chunk in results for r in chunk]  # type: ignore[union-attr]
    finally:
        if bar is not None:
            bar.close()
