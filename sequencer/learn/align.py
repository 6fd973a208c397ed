"""Split and merge so every trial has the same episodes in the same order (METHOD.md step 2).

The consensus is the label sequence closest, in summed edit distance weighted by how many trials
share it, to all the others (the most common one when a majority agrees). A trial whose
sequence differs is repaired by merging spurious episodes: repeatedly, among the episodes shorter
than ``spurious_fraction`` of the trial's median episode, the one whose removal brings the
sequence closest to the consensus is given to its neighbours (joined when both have one label,
otherwise split at its middle), the shortest first on ties. A trial still different, because an
episode is missing, mislabelled, or too long to be noise, is excluded, by name and with the
reason. There is no split of an episode: a missing motor change cannot be invented where the
operator made none, so such a trial is excluded rather than cut by guesswork.

A ``stop`` shorter than ``min_stop`` samples (per trial) is merged like a spurious episode
whatever its length against the median, unless most demonstrations have it there: then the
consensus has it (every trial that lacks it is one edit away, every one that has it none), and
it is an episode of the route (the operator waits at a door) rather than a moment's hesitation.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ima.errors import ImaError
from sequencer.learn.segment import STOP, Segmentation


def edit_distance(a: Sequence[str], b: Sequence[str]) -> int:
    """Levenshtein distance between two label sequences."""
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, 1):
        cur = [i]
        for j, y in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y)))
        prev = cur
    return prev[-1]


@dataclass
class Alignment:
    """The consensus episode labels, each kept trial's episodes, and who was left out and why."""

    labels: tuple[str, ...]
    episodes: dict[str, list[tuple[int, int]]]
    excluded: dict[str, str] = field(default_factory=dict)
    merged: dict[str, list[str]] = field(default_factory=dict)

    @property
    def included(self) -> list[str]:
        return list(self.episodes)


def consensus(sequences: Sequence[tuple[str, ...]]) -> tuple[str, ...]:
    counts = Counter(sequences)
    return min(
        counts,
        key=lambda s: (sum(n * edit_distance(s, o) for o, n in counts.items()), -counts[s], len(s)),
    )


def _remove(episodes: list[tuple[int, int, str]], j: int) -> list[tuple[int, int, str]]:
    """Give episode j to its neighbours and join neighbours that now share a label."""
    a, b, _ = episodes[j]
    out: list[list[Any]] = [list(e) for e in episodes]
    if j == 0:
        out[1][0] = a
    elif j == len(out) - 1:
        out[j - 1][1] = b
    elif out[j - 1][2] == out[j + 1][2]:
        out[j - 1][1] = out[j + 1][1]
        del out[j + 1]
    else:
        mid = (a + b) // 2
        out[j - 1][1] = mid
        out[j + 1][0] = mid
    del out[j]
    return [(int(s), int(e), str(lab)) for s, e, lab in out]


def _repair(
    eps: list[tuple[int, int, str]], target: tuple[str, ...], max_len: float, min_stop: int = 0
) -> tuple[list[tuple[int, int, str]], list[str], str | None]:
    notes: list[str] = []
    while tuple(e[2] for e in eps) != target:
        dist = edit_distance([e[2] for e in eps], target)
        best = None
        for j, (a, b, lab) in enumerate(eps):
            short_stop = lab == STOP and b - a < min_stop
            if len(eps) < 2 or (b - a > max_len and not short_stop):
                continue
            cand = _remove(eps, j)
            d = edit_distance([e[2] for e in cand], target)
            if d < dist and (best is None or (d, b - a) < best[0]):
                best = ((d, b - a), j, cand)
        if best is None:
            seq = " ".join(e[2] for e in eps)
            return (
                eps,
                notes,
                (
                    f"its episodes [{seq}] cannot be merged into the consensus "
                    f"[{' '.join(target)}]: "
                    "an episode is missing, mislabelled or too long to be spurious"
                ),
            )
        _, j, cand = best
        a, b, lab = eps[j]
        notes.append(f"merged the {b - a}-sample '{lab}' episode at samples {a}:{b}")
        eps = cand
    return eps, notes, None


def align(
    segmentations: dict[str, Segmentation],
    spurious_fraction: float = 0.34,
    min_stop: dict[str, int] | None = None,
) -> Alignment:
    """Bring every trial to the consensus episodes; ImaError when fewer than two remain.
    ``min_stop``: per trial, the samples below which a stop is a hesitation (module doc)."""
    seqs = {n: s.episode_labels for n, s in segmentations.items()}
    target = consensus(list(seqs.values()))
    result = Alignment(labels=target, episodes={})
    for name, seg in segmentations.items():
        eps = [(a, b, lab) for (a, b), lab in zip(seg.episodes, seg.episode_labels, strict=True)]
        max_len = spurious_fraction * float(np.median([b - a for a, b, _ in eps]))
        eps, notes, reason = _repair(eps, target, max_len, (min_stop or {}).get(name, 0))
        if reason is not None:
            result.excluded[name] = reason
            continue
        if notes:
            result.merged[name] = notes
        result.episodes[name] = [(a, b) for a, b, _ in eps]
    if len(result.episodes) < 2:
        why = "; ".join(f"'{n}': {r}" for n, r in result.excluded.items())
        raise ImaError(
            f"only {len(result.episodes)} trial(s) share the episode sequence "
            f"[{' '.join(target)}]; at least two are needed",
            hint=f"excluded {why}" if why else "record more trials",
        )
    return result
