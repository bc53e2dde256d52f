"""Per-call timing shared by the benchmarks: the best of several repeats of a plain call.

The call is timed as the statement ``function(a0, a1, ...)`` (no lambda around it), so the
figure is what a caller's own loop pays: the call, argument reading, kernel and result.
"""

from __future__ import annotations

import timeit
from collections.abc import Callable, Mapping, Sequence

__all__ = ["per_call_ns"]


def per_call_ns(function: Callable[..., object], arguments: Sequence[object],
                number: int, repeat: int = 5,
                keywords: Mapping[str, object] | None = None) -> float:
    """Best-of-``repeat`` time of ``function(*arguments, **keywords)`` in ns per call.

    ``arguments`` must be a tuple or list of the call's arguments (a one-element tuple for
    one argument): an array passed alone would be unpacked into its rows. ``keywords`` (e.g.
    ``{"out": arrays}``) are written into the statement as ``name=k_name``.
    """
    if not isinstance(arguments, tuple | list):
        raise TypeError(f"arguments must be a tuple of the call's arguments, got "
                        f"{type(arguments).__name__}")
    names = [f"a{index}" for index in range(len(arguments))]
    namespace = {"function": function, **dict(zip(names, arguments, strict=True))}
    for name, value in (keywords or {}).items():
        names.append(f"{name}=k_{name}")
        namespace[f"k_{name}"] = value
    timer = timeit.Timer(f"function({', '.join(names)})", globals=namespace)
    return min(timer.repeat(number=number, repeat=repeat)) / number * 1e9
