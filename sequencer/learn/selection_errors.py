"""How wrong a feature selection from few trials is, measured against one from many.

The thesis (Ch. VIII, "Number of Teleoperation Trials") re-ran its selection on every 2-, 3- and
4-trial combination of its five teach trials and compared each with the five-trial selection:
a **type-I** error "regards a random signal as a salient feature", a **type-II** error "regards
a salient feature as a random signal" (21%/11%, 18%/9.2%, 5.4%/4.3%). It gives no denominators,
so this module states them, as rates in the statistical sense:

* type-I rate = |selected - reference| / |candidates - reference|: of the (boundary, feature)
  pairs the reference judges random, the fraction the selection kept (false-positive rate);
* type-II rate = |reference - selected| / |reference|: of the pairs the reference judges
  salient, the fraction the selection dropped (false-negative rate).

An empty denominator makes its rate 0 (nothing of that kind could be got wrong). A combination's
rates are averaged over all combinations of a size, as the thesis's table does.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Collection, Hashable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, TypeVar

import numpy as np

from ima.errors import ImaError, ImaWarning

T = TypeVar("T")
Item = Hashable
"""A selectable item; the pipeline uses (boundary, feature name) tuples."""

_ENUMERATE_LIMIT = 1_000_000


class ErrorRates(NamedTuple):
    """Type-I (random kept) and type-II (salient dropped) rates of one selection, in [0, 1]."""

    type_i: float
    type_ii: float


def selection_errors(
    selected: Collection[Item], reference_salient: Collection[Item], candidates: Collection[Item]
) -> ErrorRates:
    """Error rates of ``selected`` against ``reference_salient``, both drawn from ``candidates``."""
    chosen, reference, pool = set(selected), set(reference_salient), set(candidates)
    for name, items in (("selected", chosen), ("reference_salient", reference)):
        stray = items - pool
        if stray:
            shown = ", ".join(sorted(map(repr, stray))[:5])
            raise ImaError(
                f"{len(stray)} {name} item(s) are not candidates: {shown}",
                key=name,
                hint="pass every (boundary, feature) pair any selection can name as candidates",
            )
    random = pool - reference
    type_i = len(chosen - reference) / len(random) if random else 0.0
    type_ii = len(reference - chosen) / len(reference) if reference else 0.0
    return ErrorRates(type_i, type_ii)


@dataclass(frozen=True)
class SubsetErrorRates:
    """Error rates of the selections from every evaluated combination of ``size`` trials."""

    size: int
    type_i: float
    type_ii: float
    type_i_std: float
    type_ii_std: float
    n: int
    n_possible: int
    combinations: tuple[tuple[int, ...], ...]
    rates: tuple[ErrorRates, ...]

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-ready numbers (per-combination detail as lists)."""
        return {
            "size": self.size,
            "type_i": self.type_i,
            "type_ii": self.type_ii,
            "type_i_std": self.type_i_std,
            "type_ii_std": self.type_ii_std,
            "n": self.n,
            "n_possible": self.n_possible,
            "combinations": [list(c) for c in self.combinations],
            "rates": [list(r) for r in self.rates],
        }


def _combinations(
    n: int, k: int, limit: int | None, rng: np.random.Generator
) -> Iterator[tuple[int, ...]]:
    """All k-subsets of range(n) in order, or a seeded sample of ``limit`` distinct ones."""
    total = math.comb(n, k)
    if limit is None or total <= limit:
        yield from itertools.combinations(range(n), k)
        return
    if total <= _ENUMERATE_LIMIT:
        every = list(itertools.combinations(range(n), k))
        for i in np.sort(rng.choice(total, size=limit, replace=False)):
            yield every[int(i)]
        return
    drawn: set[tuple[int, ...]] = set()
    while len(drawn) < limit:
        drawn.add(tuple(sorted(int(i) for i in rng.choice(n, size=k, replace=False))))
    yield from sorted(drawn)


def subset_error_rates(
    trials: Sequence[T],
    reference_trials: Sequence[T],
    *,
    select: Callable[[list[T]], Collection[Item]],
    candidates: Collection[Item],
    sizes: Sequence[int] = (2, 3, 4, 5, 6, 7),
    max_combinations: int | None = None,
    seed: int | np.random.Generator = 0,
) -> dict[int, SubsetErrorRates]:
    """Select from every ``k``-combination of ``trials`` and score it against the reference.

    The reference is ``select(reference_trials)``, computed once; it may be the same trials (the
    thesis compared with its five-trial selection) or a larger set. Sizes larger than
    ``len(trials)`` are left out with an :class:`ImaWarning`. With ``max_combinations``, a size
    with more combinations than that is scored on a seeded random sample of distinct ones.
    """
    if not trials:
        raise ImaError("no trials to combine", key="trials", hint="pass the teach trials")
    if not reference_trials:
        raise ImaError(
            "no reference trials",
            key="reference_trials",
            hint="pass the large trial set whose selection is taken as the truth",
        )
    if max_combinations is not None and max_combinations < 1:
        raise ImaError(
            f"max_combinations must be >= 1 or None, got {max_combinations}", key="max_combinations"
        )
    for k in sizes:
        if k < 1:
            raise ImaError(f"a combination size must be >= 1, got {k}", key="sizes")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    pool = set(candidates)
    reference = set(select(list(reference_trials)))
    too_large = sorted(k for k in set(sizes) if k > len(trials))
    if too_large:
        warnings.warn(
            f"combination sizes {too_large} left out: only {len(trials)} trials were given",
            ImaWarning,
            stacklevel=2,
        )
    results: dict[int, SubsetErrorRates] = {}
    for k in sorted(set(sizes) - set(too_large)):
        combos = tuple(_combinations(len(trials), k, max_combinations, rng))
        rates = tuple(
            selection_errors(select([trials[i] for i in c]), reference, pool) for c in combos
        )
        table = np.array(rates, dtype=np.float64).reshape(-1, 2)
        mean, std = table.mean(axis=0), table.std(axis=0)
        results[k] = SubsetErrorRates(
            size=k,
            type_i=float(mean[0]),
            type_ii=float(mean[1]),
            type_i_std=float(std[0]),
            type_ii_std=float(std[1]),
            n=len(combos),
            n_possible=math.comb(len(trials), k),
            combinations=combos,
            rates=rates,
        )
    return results
