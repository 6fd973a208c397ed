"""Type-I/II error rates of feature selections, on hand-built cases with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ima.errors import ImaError, ImaWarning
from sequencer.learn.selection_errors import ErrorRates, selection_errors, subset_error_rates

A, B, C, D = (1, "laser"), (1, "dmu"), (2, "hue 1"), (2, "sonar 3")
CANDIDATES = {A, B, C, D}
# Toy trials: the (boundary, feature) pairs that were consistent in each trial.
TRIALS = [
    frozenset({A, B}),
    frozenset({A, B, C}),
    frozenset({A, C}),
    frozenset({B, D}),
    frozenset({A, B}),
]


def majority(chosen: list[frozenset]) -> set:
    """A pair is selected when it is consistent in a strict majority of the chosen trials."""
    return {item for item in CANDIDATES if 2 * sum(item in t for t in chosen) > len(chosen)}


def test_known_answer_half_and_half() -> None:
    assert selection_errors({A, C}, {A, B}, CANDIDATES) == ErrorRates(0.5, 0.5)


def test_perfect_all_and_empty_selections() -> None:
    assert selection_errors({A, B}, {A, B}, CANDIDATES) == (0.0, 0.0)
    assert selection_errors(CANDIDATES, {A, B}, CANDIDATES) == (1.0, 0.0)
    assert selection_errors(set(), {A, B}, CANDIDATES) == (0.0, 1.0)
    assert selection_errors({A, B, C}, {A}, CANDIDATES) == pytest.approx((2 / 3, 0.0))


def test_empty_denominators_give_zero_rates() -> None:
    # nothing is salient: no salient pair could be dropped, type II is 0 by rule
    assert selection_errors({A}, set(), CANDIDATES) == (0.25, 0.0)
    # everything is salient: no random pair could be kept, type I is 0 by rule
    assert selection_errors({A}, CANDIDATES, CANDIDATES) == (0.0, 0.75)
    assert selection_errors(set(), set(), set()) == (0.0, 0.0)


def test_items_outside_the_candidates_raise() -> None:
    with pytest.raises(ImaError, match="selected"):
        selection_errors({(9, "compass")}, {A}, CANDIDATES)
    with pytest.raises(ImaError, match="reference_salient"):
        selection_errors({A}, {(9, "compass")}, CANDIDATES)


@pytest.mark.slow
@given(st.sets(st.integers(0, 9)), st.sets(st.integers(0, 9)))
def test_rates_are_fractions_and_count_what_they_say(selected: set, reference: set) -> None:
    pool = set(range(10))
    type_i, type_ii = selection_errors(selected, reference, pool)
    assert 0.0 <= type_i <= 1.0 and 0.0 <= type_ii <= 1.0
    random = pool - reference
    assert type_i * len(random) == pytest.approx(len(selected - reference))
    assert type_ii * len(reference) == pytest.approx(len(reference - selected))


def test_subset_rates_match_the_hand_count() -> None:
    with pytest.warns(ImaWarning, match=r"sizes \[6, 7\]"):
        table = subset_error_rates(TRIALS, TRIALS, select=majority, candidates=CANDIDATES)
    assert sorted(table) == [2, 3, 4, 5]
    # reference {A, B}. Pairs need both trials: {0,1},{0,4},{1,4} exact; {1,2} keeps C and
    # drops B; {2,3} keeps nothing; the other five keep one of A, B.
    two = table[2]
    assert (two.n, two.n_possible) == (10, 10)
    assert two.type_i == pytest.approx(0.05)
    assert two.type_ii == pytest.approx(0.4)
    # triples need two of three: {0,1,2}, {1,2,3}, {1,2,4} also keep C, none drops A or B
    three = table[3]
    assert three.type_i == pytest.approx(0.15)
    assert three.type_ii == 0.0
    assert three.type_i_std == pytest.approx(math.sqrt(0.0525))
    assert (table[4].type_i, table[4].type_ii, table[4].n) == (0.0, 0.0, 5)
    assert (table[5].type_i, table[5].type_ii, table[5].n) == (0.0, 0.0, 1)
    assert three.combinations[0] == (0, 1, 2)
    assert three.rates[0] == ErrorRates(0.5, 0.0)


def test_a_separate_reference_set_is_selected_once_and_used() -> None:
    calls: list[int] = []

    def counting(chosen: list[frozenset]) -> set:
        calls.append(len(chosen))
        return majority(chosen)

    reference = [frozenset({A, C})] * 7  # a reference that trusts A and C
    table = subset_error_rates(
        TRIALS, reference, select=counting, candidates=CANDIDATES, sizes=(5,)
    )
    assert calls == [7, 5]
    # all five select {A, B}: B is random to this reference (1 of {B, D}), C dropped (1 of 2)
    assert (table[5].type_i, table[5].type_ii) == (0.5, 0.5)


def test_sampling_is_seeded_distinct_and_bounded() -> None:
    trials = [frozenset({A, B})] * 12
    first = subset_error_rates(
        trials,
        trials,
        select=majority,
        candidates=CANDIDATES,
        sizes=(6,),
        max_combinations=20,
        seed=4,
    )[6]
    again = subset_error_rates(
        trials,
        trials,
        select=majority,
        candidates=CANDIDATES,
        sizes=(6,),
        max_combinations=20,
        seed=np.random.default_rng(4),
    )[6]
    assert first.n == 20 and first.n_possible == math.comb(12, 6)
    assert len(set(first.combinations)) == 20
    assert all(len(c) == 6 and list(c) == sorted(c) for c in first.combinations)
    assert first.combinations == again.combinations
    small = subset_error_rates(
        trials, trials, select=majority, candidates=CANDIDATES, sizes=(2,), max_combinations=1000
    )[2]
    assert small.n == math.comb(12, 2)


def test_sampling_without_enumerating_when_combinations_are_too_many() -> None:
    trials = [frozenset({A, B})] * 30  # C(30, 15) > 1e8
    row = subset_error_rates(
        trials,
        trials,
        select=majority,
        candidates=CANDIDATES,
        sizes=(15,),
        max_combinations=5,
        seed=1,
    )[15]
    assert row.n == 5 and len(set(row.combinations)) == 5
    assert row.n_possible == math.comb(30, 15)
    assert (row.type_i, row.type_ii) == (0.0, 0.0)


def test_as_dict_is_plain_data() -> None:
    row = subset_error_rates(TRIALS, TRIALS, select=majority, candidates=CANDIDATES, sizes=(4,))[
        4
    ].as_dict()
    assert row["n"] == 5 and row["type_i"] == 0.0
    assert row["combinations"][0] == [0, 1, 2, 3]


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"trials": []}, "trials"),
        ({"reference_trials": []}, "reference_trials"),
        ({"sizes": (0,)}, "sizes"),
        ({"max_combinations": 0}, "max_combinations"),
    ],
)
def test_bad_arguments_raise_ima_error(kwargs: dict, key: str) -> None:
    args = {
        "trials": TRIALS,
        "reference_trials": TRIALS,
        "select": majority,
        "candidates": CANDIDATES,
        **kwargs,
    }
    trials, reference = args.pop("trials"), args.pop("reference_trials")
    with pytest.raises(ImaError) as err:
        subset_error_rates(trials, reference, **args)
    assert err.value.key == key
