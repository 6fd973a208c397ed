"""Fuzz over every loader: graph, robot description, world, FSM file, a recordings folder, and
``ima inspect``/``ima learn`` on it. Whatever the bytes: loaded, or one ImaError naming the file
(and the line and key of a swapped value); never a traceback, never past the time bound."""

from __future__ import annotations

import random
import shutil
from pathlib import Path

import pytest
from fuzz_corpus import (
    LOADERS,
    Case,
    Outcome,
    attempt,
    damaged,
    file_cases,
    quiet,
    recording_cases,
    structured,
    synthetic_recording,
    valid_files,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ima.cli import main
from sequencer.learn.dataset import load_trials

FILES = valid_files()


def check_file_case(case: Case, path: Path) -> None:
    path.write_bytes(case.data)
    result = attempt(lambda: LOADERS[case.loader](path))
    assert result.outcome in (Outcome.LOADED, Outcome.REFUSED), (case.how, result.text)
    if result.outcome is Outcome.REFUSED:
        assert result.names(path), (case.how, result.text)
        if case.key is not None:  # a value swapped in a well-formed file: its line is known
            assert result.error is not None and result.error.line is not None, case.how


@pytest.mark.parametrize("loader", sorted(LOADERS))
def test_the_valid_file_of_each_format_loads(tmp_path: Path, loader: str) -> None:
    path = tmp_path / "ok.yaml"
    path.write_text(FILES[loader])
    assert attempt(lambda: LOADERS[loader](path)).outcome is Outcome.LOADED


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    loader=st.sampled_from(sorted(LOADERS)),
    seed=st.integers(0, 2**32 - 1),
    how=st.sampled_from(["structured", "bytes"]),
)
def test_any_mutation_of_a_valid_file_loads_or_is_refused_naming_it(
    tmp_path_factory: pytest.TempPathFactory, loader: str, seed: int, how: str
) -> None:
    rng = random.Random(seed)
    if how == "structured":
        case = structured(loader, FILES[loader], rng)
    else:
        what, data = damaged(FILES[loader].encode(), rng)
        case = Case(loader, what, data)
    check_file_case(case, tmp_path_factory.mktemp("fuzz") / f"{loader}.yaml")


def test_a_fixed_corpus_of_file_cases(tmp_path: Path) -> None:
    """The seeded corpus ``benchmarks/faults.py`` counts, so the figure and the suite agree."""
    for i, case in enumerate(file_cases(seed=0, n=200)):
        check_file_case(case, tmp_path / f"case{i}.yaml")


@pytest.fixture(scope="module")
def valid_trial(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    return synthetic_recording(tmp_path_factory.mktemp("valid") / "trial_000.mcap")


def check_recording_folder(folder: Path, bad: Path) -> None:
    loaded = attempt(lambda: load_trials(folder))
    assert loaded.outcome in (Outcome.LOADED, Outcome.REFUSED), loaded.text
    if loaded.outcome is Outcome.REFUSED:
        assert loaded.names(bad) or loaded.names(folder), loaded.text
    codes: list[int] = []

    def inspect() -> None:
        with quiet():
            codes.append(main(["inspect", str(folder)]))

    inspected = attempt(inspect)
    assert inspected.outcome is Outcome.LOADED, inspected.text
    assert codes[0] in (0, 1)  # 1: a trial is damaged or unreadable, and the table says which


@pytest.mark.filterwarnings("ignore::UserWarning")
@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_damaged_or_foreign_recording_in_a_folder_is_read_or_refused_naming_it(
    tmp_path_factory: pytest.TempPathFactory, valid_trial: bytes, seed: int
) -> None:
    case = recording_cases(valid_trial, seed, 1)[0]
    folder = tmp_path_factory.mktemp("recordings")
    (folder / "trial_000.mcap").write_bytes(valid_trial)
    bad = folder / "trial_001.mcap"
    bad.write_bytes(case.data)
    check_recording_folder(folder, bad)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_ima_learn_on_taught_trials_with_one_damaged_exits_0_or_2(
    route_models, tmp_path: Path
) -> None:
    route_models.fsm("route1")
    source = route_models.data("route1")
    trials = sorted(source.glob("trial_*.mcap"))
    for i, case in enumerate(recording_cases(trials[0].read_bytes(), seed=5, n=6)):
        folder = tmp_path / f"data{i}"
        folder.mkdir()
        for t in trials[1:4]:
            shutil.copy(t, folder / t.name)
        (folder / "trial_009.mcap").write_bytes(case.data)
        codes: list[int] = []

        args = ["learn", str(folder), "--out", str(tmp_path / f"m{i}"), "--no-report"]

        def learn(args: list[str] = args, codes: list[int] = codes) -> None:
            with quiet():
                codes.append(main(args))

        result = attempt(learn, bound=120.0)
        assert result.outcome is Outcome.LOADED, (case.how, result.text)
        assert codes[0] in (0, 2), case.how
