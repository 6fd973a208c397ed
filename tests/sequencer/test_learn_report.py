"""The learning report's figures are readable: units on every axis, legends, big enough panels,
headings drawn without the jump at the wrap, and every figure linked from the page.

The figures are the ones ``write_report`` saves, caught on their way to disk (``report_figures``
wrapped), so what is checked is what was written. The page size is cut to three panels so a few
salient features already need several pages; fewer features keep the test fast.
"""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.image import imread
from matplotlib.text import Text
from synthetic import make_trials

from ima.messages import DMU_COMPONENTS
from sequencer.features.candidates import SensorLayout, candidates
from sequencer.learn import report, report_curves
from sequencer.learn.pipeline import LearnConfig, learn
from sequencer.learn.select import SelectionConfig
from sequencer.learn.units import UNKNOWN, feature_unit

pytestmark = pytest.mark.slow  # the module's fixture alone takes seconds

FEATURES = ("laser.longest_segment", "sonar.0", "dmu.vx", "dmu.az", "dmu.yaw", "compass")
PAGE = 3
UNIT = re.compile(r"\(([^()]+)\)")
LINK = re.compile(r"!\[[^\]]*\]\(figures/([^)]+\.png)\)")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    thesis = SelectionConfig(criterion="thesis")  # many salient features: every page kind
    result = learn(
        make_trials(4, seed=3, frames=False), LearnConfig(features=FEATURES, selection=thesis)
    )
    out = tmp_path_factory.mktemp("model")
    caught: list[report.ReportFigure] = []
    build = report.report_figures

    def catch(res):
        for f in build(res):
            caught.append(f)
            yield f

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(report, "report_figures", catch)
        mp.setattr(report, "PER_PAGE", PAGE)
        page = report.write_report(result, out, figures="png")
    for f in caught:  # laid out here as the saver laid it out (the files are saved by forks)
        f.figure.draw_without_rendering()
    return result, page, {f.file: f.figure for f in caught}


def _panels(fig: Figure) -> list[Axes]:
    return [ax for ax in fig.axes if ax.get_visible()]


def _group(ax: Axes) -> list[Axes]:
    """A panel and its twins: the axes sharing its x axis."""
    return [a for a in ax.get_shared_x_axes().get_siblings(ax) if a.get_visible()]


def _labelled(ax: Axes) -> list[str]:
    return [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def _legend_texts(fig: Figure, axes: list[Axes]) -> set[str]:
    """What the legends a panel can be read with say: the figure's and its own."""
    legends = list(fig.legends) + [a.get_legend() for a in axes if a.get_legend() is not None]
    return {t.get_text() for lg in legends for t in lg.get_texts()}


def _feature_of(ax: Axes) -> str | None:
    """The feature a panel plots, named at the start of its left axis label."""
    name = ax.get_ylabel().split(" (")[0]
    return name if name in FEATURES else None


def test_the_fixture_exercises_pages_and_every_figure_kind(written):
    result, _, figures = written
    assert max(len(names) for names in result.selection.salient.values()) > PAGE
    kinds = {re.sub(r"(_b\d+)?(_p\d+)?\.png$", "", name) for name in figures}
    assert kinds == {"paths", "consistency", "salient", "signals"}
    assert any("_p2" in name for name in figures)


def test_the_page_links_every_figure_and_each_is_a_non_blank_png(written):
    _, page, figures = written
    linked = LINK.findall(page.read_text())
    assert sorted(linked) == sorted(figures)
    assert sorted(p.name for p in (page.parent / "figures").glob("*.png")) == sorted(linked)
    for name in linked:
        img = imread(page.parent / "figures" / name)
        fig = figures[name]
        w, h = fig.get_size_inches() * fig.dpi
        assert img.shape[:2] == (round(h), round(w)), name
        ink = np.any(img[..., :3] < 0.9, axis=-1)
        assert 0.01 < ink.mean() < 0.8, name  # drawn on, not a blank or a solid page


def test_every_axis_is_labelled_with_a_unit(written):
    result, _, figures = written
    for name, fig in figures.items():
        for ax in _panels(fig):
            if ax.xaxis.get_visible():
                assert UNIT.search(ax.get_xlabel()), (name, ax.get_xlabel())
            else:  # a twin: the panel it shares x with carries the label
                assert any(UNIT.search(a.get_xlabel()) for a in _group(ax)), name
            if name.startswith("consistency"):
                continue  # its y axis names features, checked below
            assert UNIT.search(ax.get_ylabel()), (name, ax.get_ylabel())
            feature = _feature_of(ax)
            if feature is not None:
                unit = UNIT.search(ax.get_ylabel()).group(1).split(",")[0]
                assert unit == feature_unit(feature) != UNKNOWN
                assert f"tau = {result.chain.tau:.3g} s" in ax.get_xlabel()


def test_the_consistency_chart_names_every_scored_feature_legibly(written):
    result, _, figures = written
    for bs in result.scores.boundaries:
        ax = figures[f"consistency_b{bs.k}.png"].axes[0]
        scored = [n for n, ci in zip(result.names, bs.ci, strict=True) if np.isfinite(ci)]
        ticks = ax.get_yticklabels()
        assert [t.get_text() for t in ticks] == scored and ax.get_ylabel()
        boxes = [t.get_window_extent() for t in ticks]
        assert not any(a.overlaps(b) for a, b in itertools.pairwise(boxes))
        bold = {t.get_text() for t in ticks if t.get_fontweight() == "bold"}
        assert bold == set(result.selection.salient[bs.k])


def test_several_series_get_a_legend_naming_each(written):
    _, _, figures = written
    for name, fig in figures.items():
        several = 0
        for ax in _panels(fig):
            group = _group(ax)
            labels = [label for a in group for label in _labelled(a)]
            if len(labels) > 1:
                assert set(labels) <= _legend_texts(fig, group), (name, labels)
                several += 1
        assert several, name  # every figure of the report shows several series


def test_panels_are_large_and_the_text_is_readable(written):
    _, _, figures = written
    assert report.MIN_AXES[0] >= 4.0 and report.MIN_AXES[1] >= 2.8
    for name, fig in figures.items():
        assert fig.dpi >= 100
        panels = [ax for ax in _panels(fig) if ax.xaxis.get_visible()]  # twins ride on theirs
        assert 1 <= len(panels) <= PAGE, name
        for ax in panels:
            box = ax.get_window_extent()
            assert box.width / fig.dpi >= report.MIN_AXES[0], name
            assert box.height / fig.dpi >= report.MIN_AXES[1], name
        for text in fig.findobj(Text):
            if text.get_visible() and text.get_text().strip():
                assert text.get_fontsize() >= 8, (name, text.get_text())
        for legend in fig.legends:
            frame = legend.get_window_extent()
            assert not any(frame.overlaps(ax.get_window_extent()) for ax in _panels(fig)), name


@pytest.mark.parametrize(("feature", "period"), [("compass", 360.0), ("dmu.yaw", 2 * np.pi)])
def test_a_heading_through_the_wrap_is_drawn_without_a_jump(written, feature, period):
    result, _, figures = written
    raw = result.exemplar.feature(feature)
    assert np.abs(np.diff(raw)).max() > period / 2  # as stored, it jumps at the wrap
    drawn = 0
    for name, fig in figures.items():
        for ax in _panels(fig):
            if _feature_of(ax) != feature:
                continue
            assert "unwrapped" in ax.get_ylabel()
            for line in ax.get_lines():
                y = np.asarray(line.get_ydata(), dtype=float)
                if len(y) < 3:
                    continue  # a boundary's vertical line
                assert np.abs(np.diff(y)).max() < period / 2, (name, line.get_label())
                drawn += 1
            if name.startswith("signals"):
                mean = next(ln for ln in ax.get_lines() if ln.get_label() == report.MEAN)
                moved = np.asarray(mean.get_ydata()) - raw  # the same angles, only unwrapped
                assert np.allclose(np.round(moved / period) * period, moved, atol=1e-9)
    assert drawn >= 2  # in the signals pages and against the motor at some boundary


def test_unwrapping_keeps_a_turn_that_fits_and_centres_one_that_does_not():
    steady = np.full(20, 200.0)
    m, t = report_curves.unwrapped(steady, np.stack([steady - 360, steady + 1]), 360.0)
    assert np.allclose(m, 200.0) and np.allclose(t, [steady, steady + 1])
    north = np.mod(np.linspace(-10, 10, 21), 360.0)  # 350 .. 359, 0 .. 10
    m, t = report_curves.unwrapped(north, north[None], 360.0)
    assert np.allclose(m, np.linspace(-10, 10, 21)) and np.allclose(t[0], m)


def test_pages_split_evenly_and_keep_the_order():
    names = [f"f{i}" for i in range(17)]
    split = report.pages(names, 8)
    assert [len(p) for p in split] == [6, 6, 5]
    assert [n for p in split for n in p] == names
    assert report.pages(names[:8], 8) == [names[:8]] and report.pages([], 8) == []
    assert report.PER_PAGE <= 9
    assert report.page_name("signals", 1, 1) == "signals.png"
    assert report.page_name("signals", 2, 3) == "signals_p2.png"


def test_every_candidate_has_a_unit():
    units = {name: feature_unit(name) for name in candidates(SensorLayout.infer(
        {"sonar": np.zeros((1, 17)), "laser": np.zeros((1, 181)), "odom": 0, "dmu": 0,
         "compass": 0}, True))}  # fmt: skip
    assert UNKNOWN not in units.values()
    assert {feature_unit(f"dmu.{c}") for c in DMU_COMPONENTS} == {
        "m", "m/s", "m/s²", "rad", "rad/s"
    }  # fmt: skip
    assert units["laser.front"] == units["sonar.3"] == units["odom.x"] == "m"
    assert units["compass"] == "deg" and units["odom.theta"] == units["dmu.yaw"] == "rad"
    assert units["hue.4"] == units["edges.vertical"] == "pixels"
    assert units["laser.longest_segment"] == "beams"
    assert feature_unit("extra.0") == UNKNOWN
