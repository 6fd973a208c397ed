"""``ima learn`` end to end on synthetic trials (the recording loader replaced by the generator)."""

from __future__ import annotations

import csv

import pytest
from synthetic import make_trials

import sequencer.learn.dataset
from ima.cli import main
from sequencer.fsm.spec import read_fsm


@pytest.mark.slow
def test_ima_learn_writes_fsm_scores_and_report(tmp_path, monkeypatch, capsys):
    seen = {}

    def fake_load(folder, *a, **k):
        seen["folder"] = str(folder)
        return make_trials(4, seed=21)

    monkeypatch.setattr(sequencer.learn.dataset, "load_trials", fake_load)
    out = tmp_path / "models" / "route1"
    assert main(["learn", str(tmp_path / "data"), "--out", str(out), "--ci-threshold", "0.3"]) == 0
    assert seen["folder"].endswith("data")
    spec = read_fsm(out / "fsm.yaml")
    assert len(spec.states) == 3
    rows = list(csv.DictReader((out / "scores.csv").open()))
    assert {r["boundary"] for r in rows} == {"1", "2"}
    report = (out / "report.md").read_text()
    assert "figures/paths.svg" in report and (out / "figures" / "paths.svg").exists()
    assert "laser.longest_segment" in report
    err = capsys.readouterr().err
    assert "\r" not in err  # no progress bar when stderr is not a terminal


def test_ima_learn_reports_a_user_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sequencer.learn.dataset, "load_trials", lambda f, *a, **k: make_trials(1))
    assert main(["learn", str(tmp_path), "--out", str(tmp_path / "m")]) == 2
    assert "at least two" in capsys.readouterr().err


@pytest.mark.parametrize("flag", ["--segment=ruptures", "--index=vi"])
def test_ima_learn_options(tmp_path, monkeypatch, flag):
    monkeypatch.setattr(
        sequencer.learn.dataset,
        "load_trials",
        lambda f, *a, **k: make_trials(3, seed=4, frames=False, spurious=None),
    )
    assert main(["learn", str(tmp_path), "--out", str(tmp_path / "m"), flag, "--no-report"]) == 0
    assert (tmp_path / "m" / "fsm.yaml").exists()
