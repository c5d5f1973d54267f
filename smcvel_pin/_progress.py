"""Progress bars for long runs (tqdm: rate and ETA, on a terminal and in notebooks)."""

from __future__ import annotations

from collections.abc import Callable

from tqdm.auto import tqdm


def progress_bar(label: str, total: float = 1.0, unit: str = "") -> Callable[[float], None]:
    """A callback taking the fraction done (0..1), drawn by tqdm and closed at 1.0.

    ``total`` and ``unit`` set what the bar counts: with a trip's duration and "sim s" the
    rate it shows is the real-time factor.
    """
    bar = tqdm(
        total=total,
        desc=label,
        unit=unit or "it",
        mininterval=0.5,
        delay=1.0,
        bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} {unit} [{elapsed}<{remaining}, {rate_fmt}]",
    )

    def update(fraction: float) -> None:
        bar.update(min(total, fraction * total) - bar.n)
        if fraction >= 1.0:
            bar.close()

    return update


__all__ = ["progress_bar"]
