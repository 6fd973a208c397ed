"""``ima experiment thesis``: the report writer, the thesis-style readings, and a quick run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from commands.experiments.analysis import by_sensor, diagnose, failures, sensor_of, transitions
from commands.experiments.cli import parse_only
from commands.experiments.report import markdown, write
from commands.harness.evaluation import EvaluationResult, TrialOutcome
from commands.harness.trial import Ending
from ima.cli import main
from ima.errors import ImaError
from sequencer.fsm.events import StateChange, Trigger

SMALL = {
    "outdoor": {
        "title": "Outdoor route",
        "rows": [["success", "12/15 (80%)", "14/15 (93%)"], ["failures in episode", "3", "5"]],
        "figures": ["figures/outdoor.png"],
        "notes": ["failed trial 3: episode 5: boundary 4's guard fired 2.0 m early"],
        "summary": {"successes": 14, "trials": 15},
        "seconds": 12.0,
    },
    "indexes": {"title": "CI vs VI", "rows": [["CI | VI", "compatible", 0.98]], "summary": {}},
}


def test_report_has_one_table_per_experiment_with_the_thesis_beside_ours(tmp_path):
    report = write(tmp_path, SMALL, "full run")
    text = report.read_text()
    assert text.count("| what | thesis | ours |") == 2
    assert "| success | 12/15 (80%) | 14/15 (93%) |" in text
    assert "![outdoor](figures/outdoor.png)" in text
    assert "CI \\| VI" in text  # a pipe in a cell does not break the table
    assert "`outdoor` (12 s)" in text
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["outdoor"]["summary"] == {"successes": 14, "trials": 15}
    assert doc["outdoor"]["seconds"] == 12.0
    assert doc["indexes"]["figures"] == []


def test_a_row_without_three_cells_is_refused():
    with pytest.raises(ImaError, match="indexes"):
        markdown({"indexes": {"title": "x", "rows": [["only", "two"]]}})
    with pytest.raises(ImaError, match="lacks rows"):
        markdown({"outdoor": {"title": "x"}})


def test_only_names_known_experiments():
    known = ["outdoor", "indexes", "attention"]
    assert parse_only("indexes, attention", known) == ["indexes", "attention"]
    assert parse_only(None, known) == known
    with pytest.raises(ImaError, match="nonsense"):
        parse_only("indexes,nonsense", known)


def test_features_are_listed_by_sensor_the_thesis_way():
    assert sensor_of("hue.0") == "hue 1" and sensor_of("hue.9") == "hue 10"
    names = ["hue.9", "dmu.yaw", "laser.longest_segment", "hue.0", "compass", "laser.front"]
    assert by_sensor(names) == "laser, compass, DMU, hue 1, hue 10"
    assert by_sensor([]) == "none"


def _result(
    trajectory: np.ndarray, events: list[StateChange], report: str, final: float, ending: Ending
) -> tuple:
    """A 20 m straight mean path along x with its turn (boundary 1) at x = 10 m."""
    path = np.column_stack([np.linspace(0, 20, 201), np.zeros(201), np.zeros(201)])
    outcome = TrialOutcome(
        index=0,
        seed=7,
        start=(0.0, 0.0, 0.0),
        success=False,
        final_error=final,
        deviation_mean=0.0,
        deviation_std=0.0,
        collisions=0,
        time=len(trajectory) / 10,
        ending=ending,
        end_state=events[-1].state,
        report=report,
        changes=events,
        trajectory=trajectory,
    )
    result = EvaluationResult("w", "r", "learned", {}, (20.0, 0.0), path, [outcome])
    return result, outcome


def test_a_guard_that_fires_five_metres_early_is_named():
    xs = np.linspace(0.1, 12.0, 120)  # 10 Hz at 1 m/s: at t = 4.0 s the robot is at x = 4.0 m
    traj = np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)])
    start = StateChange(0.1, "e1", "", Trigger.START)
    crossing = StateChange(4.0, "e2", "e1", Trigger.GUARDS, boundary=1)
    end = StateChange(9.0, "e2", "e2", Trigger.END_DISTANCE)
    done = "route done in e2 (end-distance)"
    result, outcome = _result(traj, [start, crossing, end], done, 8.0, Ending.ROUTE_DONE)
    assert transitions(outcome) == [crossing]
    text = diagnose(result, outcome, (0, 100))
    assert text.startswith("episode 2:")
    assert "boundary 1's guard fired 6.0 m early" in text
    rows = failures(result, (0, 100))
    assert rows == [{"trial": 0, "seed": 7, "episode": "2", "why": text}]


def test_a_guard_that_never_fires_is_named_with_the_watchdog_report():
    xs = np.linspace(0.1, 14.0, 140)
    traj = np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)])
    start = StateChange(0.1, "e1", "", Trigger.START)
    failed = StateChange(13.0, "e1", "", Trigger.FAILURE)
    report = "watchdog: e1 outlived it"
    result, outcome = _result(traj, [start, failed], report, 6.0, Ending.WATCHDOG)
    text = diagnose(result, outcome, (0, 100))
    assert text == "episode 1: no guard fired out of e1: watchdog: e1 outlived it"


@pytest.mark.slow
def test_quick_indexes_and_attention_end_to_end(tmp_path: Path, capsys):
    out = tmp_path / "results"
    only = "indexes,attention"
    code = main(["experiment", "thesis", "--out", str(out), "--only", only, "--quick"])
    assert code == 0
    doc = json.loads((out / "summary.json").read_text())
    assert set(doc) == {"indexes", "attention"}
    for model in ("fgh3 route 1", "campus sidewalk"):
        rho = doc["indexes"]["summary"][model]["spearman_pooled"]
        assert 0.5 < rho <= 1.0  # L1 and L2 of the same deviations rank features alike
    consistency = doc["attention"]["summary"]["consistency"]
    assert len(consistency) == 5  # three episodes' middles and two boundaries' approaches
    assert all(0.0 <= v <= 1.0 for v in consistency.values())
    text = (out / "report.md").read_text()
    assert "Figs. 98-99" in text and "Fig. 101" in text
    for fig in doc["indexes"]["figures"] + doc["attention"]["figures"]:
        assert (out / fig).stat().st_size > 10_000
    assert "== 1/2 indexes" in capsys.readouterr().err


def test_without_the_uniqueness_criterion_the_flickering_lamp_becomes_a_trigger():
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sequencer"))
    from synthetic import make_trials

    from sequencer.learn.pipeline import LearnConfig, learn
    from sequencer.learn.select import SelectionConfig

    trials = make_trials(5, seed=3)
    with_u = learn(trials).selection
    without = learn(trials, LearnConfig(selection=SelectionConfig(uniqueness=False))).selection
    assert not with_u.uniqueness[(1, "brightness")].unique
    assert "brightness" not in {u.feature for u in with_u.triggers(1)}
    assert "brightness" in {u.feature for u in without.triggers(1)}
    assert {u.feature for u in with_u.triggers(1)} < {u.feature for u in without.triggers(1)}


def _synthetic_without_uniqueness():
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sequencer"))
    from synthetic import make_trials

    from sequencer.learn.pipeline import LearnConfig, learn
    from sequencer.learn.select import SelectionConfig

    config = LearnConfig(selection=SelectionConfig(uniqueness=False, criterion="thesis"))
    return learn(make_trials(5, seed=3), config)


@pytest.mark.parametrize("n", [1, 2, 3, 6, 7, 23, 26, 997])
def test_one_guard_in_n_reaches_the_any_trigger_vote_and_none_does_not(n):
    from commands.experiments.uniqueness import any_vote

    vote = any_vote(n)
    assert 0 < vote <= 1 / n
    assert round(vote, 6) == vote  # the FSM file's six decimals keep it as it is
    assert 1 / n - vote < 1e-6


def test_any_trigger_chain_through_the_fsm_file_fires_on_one_guard(tmp_path: Path):
    from commands.experiments.uniqueness import any_trigger, single_guard
    from sequencer.features.detectors import Detector
    from sequencer.fsm.runtime import _score
    from sequencer.fsm.spec import read_fsm
    from sequencer.learn.compile import write_fsm

    result = _synthetic_without_uniqueness()
    spec = read_fsm(write_fsm(tmp_path / "fsm.yaml", any_trigger(result.chain)))
    assert [len(t.guards) for t in spec.transitions] == [len(x.guards) for x in result.chain.links]
    for t in spec.transitions:
        assert len(t.guards) > 1  # a vote of several, so "any" differs from the weighted vote
        dets = [Detector(g) for g in t.guards]
        assert _score(dets) < t.vote
        for d in dets:
            for other in dets:
                other.fired = other is d
            assert _score(dets) >= t.vote - 1e-9
    lamp = result.selection.uniqueness[(1, "brightness")]
    alone = single_guard(result.chain, lamp)
    assert [g.feature for g in alone.links[0].guards] == ["brightness"]
    assert alone.links[1].guards == result.chain.links[1].guards
    assert len(result.chain.links[0].guards) > 1  # the model itself is left as it was


@pytest.mark.parametrize("m", [2, 3, 5, 20])
def test_the_small_sample_factor_makes_the_mean_deviation_about_the_sample_mean_unbiased(m):
    from commands.experiments.trial_count import small_sample_factor

    rng = np.random.default_rng(8)
    x = rng.normal(0.0, 2.0, size=(200_000, m))
    mad = np.abs(x - x.mean(axis=1, keepdims=True)).mean()
    assert mad < 2.0 * np.sqrt(2 / np.pi) * 0.99  # biased low about the sample mean
    assert mad * small_sample_factor(m) == pytest.approx(2.0 * np.sqrt(2 / np.pi), rel=0.01)


def test_the_corrected_selection_only_tightens_the_whole_selection():
    from commands.experiments.trial_count import corrected_items, salient_items, why_rejected

    result = _synthetic_without_uniqueness()
    whole, fixed = salient_items(result), corrected_items(result)
    assert fixed <= whole and fixed
    for item in whole:
        assert why_rejected(result, item) == "passes every criterion"
    dropped = [(bs.k, n) for bs in result.scores.boundaries for n in result.scores.names]
    dropped = [i for i in dropped if i not in whole]
    assert dropped and all(why_rejected(result, i) != "passes every criterion" for i in dropped)


def test_the_comparison_is_kept_at_the_top_of_the_summary(tmp_path):
    policies = {"learned": {"slip": {"success": 10, "trials": 10}}}
    results = {
        **SMALL,
        "comparison": {
            "title": "Every policy",
            "rows": [["slip", "-", "learned 10/10"]],
            "summary": {"policies": policies},
            "top": {"policies": policies, "salient_per_boundary": {"1": 8, "2": 6}},
        },
    }
    write(tmp_path, results)
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["policies"]["learned"]["slip"] == {"success": 10, "trials": 10}
    assert doc["salient_per_boundary"] == {"1": 8, "2": 6}
    assert doc["comparison"]["summary"]["policies"] == policies
    with pytest.raises(ImaError, match="on top of an experiment"):
        write(tmp_path, {**results, "comparison": {**results["comparison"], "top": {"outdoor": 1}}})


def test_the_comparison_covers_every_case_and_policy_the_goal_names():
    from commands.experiments.comparison import POLICIES, cases
    from commands.harness.trial import DEFAULT_SEQUENCER

    names = [c.name for c in cases()]
    assert names == [
        "fgh3_route1", "fgh3_route2", "fgh3_route3", "fgh3_route4", "fgh2", "campus",
        "slip", "changed_geometry", "hasty", "jerky",
        "threeturn", "deadend", "panel", "park", "maze", "loop",
    ]  # fmt: skip
    other = "learned-fsm" if DEFAULT_SEQUENCER == "filter" else "learned-filter"
    assert set(POLICIES) == {
        "learned",
        other,
        "replay",
        "odometry",
        "odometry-oracle",
        "distance-chain",
    }
    longer = next(c for c in cases() if c.name == "changed_geometry")
    assert [s.factor for s in longer.options["stretch"]] == [1.3, 1.3]


def test_the_routes_unlike_the_corridor_corners_are_cases_on_their_own_worlds():
    from commands.experiments.comparison import cases
    from sims.world_file import load_world

    new = {c.name: c for c in cases()[10:]}
    for case in new.values():
        assert case.taught == (case.world, case.route) and case.operator == "careful"
        assert case.route in load_world(case.world).routes
        assert not case.options and case.lighting is None  # the route's own lighting
    assert {n: c.robot for n, c in new.items() if c.robot != "scooter"} == {"maze": "turtlebot3"}
    # --quick keeps one of them, so a smoke run stays short; the full run has every one
    assert [c.name for c in cases() if c.quick][10:] == ["threeturn"]
    assert all(c.quick for c in cases()[:10])


def test_the_workspace_keeps_another_robots_trials_apart(tmp_path):
    from commands.experiments.workspace import Workspace

    ws = Workspace(tmp_path)
    scooter = ws.data_folder("maze", "left_right", "careful", 0, None)
    turtle = ws.data_folder("maze", "left_right", "careful", 0, None, robot="turtlebot3")
    assert scooter != turtle and "turtlebot3" in turtle.name and "turtlebot3" not in scooter.name
