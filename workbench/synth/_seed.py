"""Random streams of the generators: every draw comes from a seed or a Generator passed in."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from workbench.errors import ConfigError

#: What the generators accept as ``seed``: an int, a sequence of ints, or a numpy Generator.
SeedLike = int | Sequence[int] | np.random.Generator


def streams(seed: SeedLike, n: int) -> tuple[np.random.Generator, ...]:
    """``n`` random streams of ``seed``, one per kind of draw (scene = 0, noise = 1).

    An int (or a sequence of ints) ``s`` gives the independent streams
    ``default_rng([s, k])`` for k = 0..n-1, as the experiments seed their runs
    (:func:`workbench.experiments.datasets.rng_for`); a Generator is used for every
    draw, in order.

    Raises
    ------
    ConfigError
        ``seed`` is None, a bool, or anything else: every draw must be reproducible.
    """
    if isinstance(seed, np.random.Generator):
        return (seed,) * n
    if isinstance(seed, bool | np.bool_) or seed is None:
        raise ConfigError(f"seed {seed!r}: pass an int, a sequence of ints or a numpy Generator")
    if isinstance(seed, int | np.integer):
        entropy = [int(seed)]
    elif isinstance(seed, Sequence) and all(
        isinstance(s, int | np.integer) and not isinstance(s, bool) for s in seed
    ):
        entropy = [int(s) for s in seed]
    else:
        raise ConfigError(f"seed {seed!r}: pass an int, a sequence of ints or a numpy Generator")
    if any(s < 0 for s in entropy):
        raise ConfigError(f"seed {seed!r} must be >= 0")
    return tuple(np.random.default_rng([*entropy, k]) for k in range(n))
