"""The model folder ``ima learn`` writes, and everything downstream reads.

One place decides what a learned route consists of on disk, so that the command, the demo and the
experiments all leave the same folder behind:

* ``fsm.yaml``: the chain as an FSM file (:mod:`sequencer.fsm.spec`), what the sequencer runs;
* ``scores.csv``: every score of every candidate at every boundary;
* ``learned_on.yaml`` (with ``robot.yaml``, and ``world.yaml`` for a world file): the robot,
  topics, clock, world and route the trials were recorded with (:mod:`sequencer.learn.learned_on`);
* ``exemplar.npz``: the mean demonstration (:mod:`sequencer.learn.demonstration`), the yardstick of
  evaluation and what the baselines follow;
* ``report.md`` and ``figures/``: the thesis's figures, unless the report is skipped;
* ``report.html`` (with ``report.json``, what it draws): the FSM, its guards and the salient
  features as one self-contained page (:mod:`sequencer.learn.report_html`), with the report.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from sequencer.learn.compile import write_fsm
from sequencer.learn.demonstration import exemplar_path, write_exemplar
from sequencer.learn.learned_on import write_learned_on
from sequencer.learn.report_html import write_report_html
from sequencer.learn.scores_table import to_csv

if TYPE_CHECKING:
    from sequencer.learn.pipeline import LearnResult

FSM_FILE = "fsm.yaml"
SCORES_FILE = "scores.csv"


def write_model(
    result: LearnResult,
    out: str | Path,
    *,
    report: bool = True,
    progress: Callable[[int, int, str], None] | None = None,
    figures: str = "svg",
) -> Path:
    """Write the model folder for a learned route; returns the FSM file's path. ``progress``
    hears ``(done, total, file)`` as each of the report's figures is written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fsm = write_fsm(out / FSM_FILE, result.chain)
    to_csv(result, out / SCORES_FILE)
    write_exemplar(out, exemplar_path(result))
    write_learned_on(out, list(result.trials.values()))
    if report:
        from sequencer.learn.report import write_report  # matplotlib only for PNG figures

        write_report(result, out, progress, figures)
        write_report_html(out, result)
    return fsm
