"""The report's figures drawn straight to SVG, read back as XML: every figure linked from the
page and well formed, every axis named with its unit, every series in the legend, every scored
feature named in the consistency chart (the salient in bold), a line for every trial and the
mean in each signals panel, and no matplotlib on the way."""

from __future__ import annotations

import itertools
import re
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from synthetic import make_trials

from sequencer.learn import report
from sequencer.learn.pipeline import LearnConfig, learn
from sequencer.learn.select import SelectionConfig
from sequencer.learn.units import feature_unit

FEATURES = ("laser.longest_segment", "sonar.0", "dmu.vx", "dmu.az", "dmu.yaw", "compass")
NS = "{http://www.w3.org/2000/svg}"
UNIT = re.compile(r"\(([^()]+)\)")
LINK = re.compile(r"!\[[^\]]*\]\(figures/([^)]+)\)")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    thesis = SelectionConfig(criterion="thesis")  # many salient features: every figure kind
    result = learn(
        make_trials(4, seed=3, frames=False), LearnConfig(features=FEATURES, selection=thesis)
    )
    out = tmp_path_factory.mktemp("model")
    heard: list[tuple[int, int, str]] = []
    page = report.write_report(result, out, lambda *a: heard.append(a))
    figures = {p.name: ET.parse(p).getroot() for p in (out / "figures").glob("*.svg")}
    return result, page, figures, heard


def _texts(root: ET.Element, cls: str) -> list[str]:
    return ["".join(t.itertext()) for t in root.iter(f"{NS}text") if t.get("class") == cls]


def test_every_figure_is_linked_written_and_announced(written):
    _, page, figures, heard = written
    linked = LINK.findall(page.read_text())
    assert sorted(linked) == sorted(figures)
    assert {re.sub(r"(_b\d+)?\.svg$", "", n) for n in linked} == {
        "paths", "consistency", "salient", "signals"}  # fmt: skip
    assert [h[0] for h in heard] == list(range(1, len(linked) + 1))
    assert {h[2] for h in heard} == set(linked) and all(h[1] == len(linked) for h in heard)


def test_every_axis_names_its_unit(written):
    result, _, figures, _ = written
    for name, root in figures.items():
        xlabels, ylabels = _texts(root, "xlabel"), _texts(root, "ylabel")
        assert xlabels and all(UNIT.search(x) for x in xlabels), name
        for y in ylabels:
            if name.startswith("consistency"):
                assert "candidate feature" in y
                continue
            assert UNIT.search(y), (name, y)
            feature = y.split(" (")[0]
            if feature in FEATURES:
                assert UNIT.search(y).group(1).split(",")[0] == feature_unit(feature)
        if name.startswith(("signals", "salient")):
            assert all(f"tau = {result.chain.tau:.3g} s" in x for x in xlabels)


def test_the_consistency_chart_names_every_scored_feature(written):
    result, _, figures, _ = written
    for bs in result.scores.boundaries:
        root = figures[f"consistency_b{bs.k}.svg"]
        names = [t for t in root.iter(f"{NS}text") if t.get("class") == "feature"]
        scored = [n for n, ci in zip(result.names, bs.ci_per_width, strict=True)
                  if np.isfinite(ci)]  # fmt: skip
        assert [t.text for t in names] == scored
        ys = [float(t.get("y")) for t in names]
        assert all(b - a >= 14 for a, b in itertools.pairwise(ys))  # 11 px text, apart
        bold = {t.text for t in names if t.get("font-weight") == "bold"}
        assert bold == set(result.selection.salient[bs.k])


def test_each_panel_draws_every_trial_and_the_legend_names_them(written):
    result, _, figures, _ = written
    root = figures["signals.svg"]
    salient = sorted({n for names in result.selection.salient.values() for n in names})
    series = [p for p in root.iter(f"{NS}polyline") if p.get("class") == "series"]
    assert len(series) == len(salient) * (len(result.normalised.trials) + 1)
    assert all(len(p.get("points", "").split()) == len(result.exemplar.mean) for p in series)
    legend = {"".join(g.itertext()).strip() for g in root.iter(f"{NS}g")
              if g.get("class") == "legend-entry"}  # fmt: skip
    assert set(result.normalised.trials) | {report.MEAN, "episode boundary"} == legend
    titles = _texts(root, "title")
    assert titles == salient
    boundaries = _texts(root, "boundary")
    assert len(boundaries) == len(salient) * len(result.normalised.boundaries)


def test_the_motor_figures_show_both_axes(written):
    result, _, figures, _ = written
    for bs in result.scores.boundaries:
        names = result.selection.salient.get(bs.k, [])
        if not names:
            continue
        root = figures[f"salient_b{bs.k}.svg"]
        right = [t for t in root.iter(f"{NS}text") if t.get("class") == "ylabel right"]
        assert len(right) == len(names) and all(f"mean {bs.motor} (" in t.text for t in right)
        assert [t.split(":")[0] for t in _texts(root, "title")] == list(names)


def test_drawing_svg_imports_no_matplotlib(tmp_path):
    import subprocess

    code = (
        "import sys; sys.path.insert(0, 'tests/sequencer'); from synthetic import make_trials;"
        "from sequencer.learn.pipeline import LearnConfig, learn;"
        "from sequencer.learn.report import write_report;"
        f"r = learn(make_trials(3, seed=1, frames=False), LearnConfig(features={FEATURES!r}));"
        f"write_report(r, {str(tmp_path)!r});"
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    assert list((tmp_path / "figures").glob("*.svg"))
