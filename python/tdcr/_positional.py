"""Keyword-only options with a deprecation path for calls that still pass them by position.

The plotting functions take what they draw, then ``ax`` (or ``axes``), and every other option
by keyword. Older versions took some options by position; :func:`legacy_positional` keeps
those calls working, with a ``DeprecationWarning``, instead of letting them fail or,
worse, bind a value to the wrong parameter.
"""

from __future__ import annotations

import functools
import inspect
import warnings
from typing import Any, Callable, Optional, Sequence, Tuple, TypeVar, cast

__all__ = ["legacy_positional"]

F = TypeVar("F", bound=Callable[..., Any])


def _n_positional(f: Callable[..., Any]) -> int:
    kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return sum(p.kind in kinds for p in inspect.signature(f).parameters.values())


def legacy_positional(
    names: Sequence[str],
    *,
    start: Optional[int] = None,
    when: Optional[Callable[[Tuple[Any, ...]], bool]] = None,
) -> Callable[[F], F]:
    """Decorator: positional arguments from index ``start`` on (default: past the function's
    positional parameters), which older versions took in the order ``names``, are passed on
    by keyword, with a DeprecationWarning that says how to call it now.

    ``when(args)`` decides whether a call uses the old order (default: it has more positional
    arguments than ``start``); it lets an old order that reuses a current position (e.g. an
    axis name where ``ax`` now is) be told apart by the argument's type. More positional
    arguments than the old order had, or a name given both ways, is a TypeError as usual.
    ``inspect.signature`` of the result is the function's own (keyword-only options)."""

    def decorate(f: F) -> F:
        n = _n_positional(f)
        first = n if start is None else start
        old = when if when is not None else (lambda args: len(args) > first)

        @functools.wraps(f)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if len(args) > first and old(args):
                extra = args[first:]
                if len(extra) > len(names):
                    raise TypeError(f"{f.__name__}() takes at most {first + len(names)} positional arguments")
                given = names[: len(extra)]
                for name in given:
                    if name in kwargs:
                        raise TypeError(f"{f.__name__}() got multiple values for argument {name!r}")
                warnings.warn(
                    f"{f.__name__}: passing {', '.join(given)} by position is deprecated; pass "
                    + ", ".join(f"{name}=..." for name in given)
                    + " by keyword",
                    DeprecationWarning,
                    stacklevel=2,
                )
                kwargs.update(zip(given, extra))
                args = args[:first]
            return f(*args, **kwargs)

        return cast(F, wrapper)

    return decorate
