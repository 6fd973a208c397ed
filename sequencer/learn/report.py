"""The learning report: the thesis's figures (Agg) and a Markdown page that links them.

* ``signals.png`` (``signals_p<i>.png`` when there are more salient features than fit one page):
  every salient feature, episode-normalised, of every trial, their mean, and the boundaries
  (thesis Figs. 50-55), a panel per feature;
* ``salient_b<k>.png`` (or ``salient_b<k>_p<i>.png``): each salient feature of B_k against the
  motor component that changes there, in a span around its window (Figs. 56-58);
* ``consistency_b<k>.png``: CI and VI per sample of every scored feature at B_k (Figs. 98-99);
* ``paths.png``: the demonstrated paths from ``pose`` (or ``odom``), Fig. 49.

Each figure is built by a function that returns it unsaved (:func:`report_figures` yields them
all), so what is drawn can be checked without reading pixels back. Panels are at least
:data:`MIN_AXES` inches of plot area at :data:`DPI`, at most :data:`PER_PAGE` to a page, every
axis labelled with its unit (:func:`~sequencer.learn.units.feature_unit`), and circular features
unwrapped along time, so a heading that passes north is drawn as the turn it is.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from sequencer.learn.report_curves import MEAN, _curves, time_label, value_label
from sequencer.learn.units import MOTOR_UNITS

if TYPE_CHECKING:  # matplotlib is imported only to draw PNG figures: SVG ones need none of it
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.typing import RcKeyType

    from sequencer.learn.pipeline import LearnResult

DPI = 100
PANEL = (5.4, 3.7)  # inches per grid cell: room for the tick and axis labels around MIN_AXES
MIN_AXES = (4.0, 2.8)  # inches of plot area a panel keeps
COLUMNS = 2
PER_PAGE = 8
FEATURE_ROW = 0.28  # inches per feature in the consistency chart: two bars and an 8 pt name
STYLE: dict[RcKeyType, float] = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "legend.fontsize": 8,
    "figure.titlesize": 11,
}
BOUNDARY = "episode boundary"
BOUNDARY_COLOUR = "0.3"
TITLE_PAD = 16  # points between a panel and its title: room for the boundary names


@dataclass(frozen=True)
class ReportFigure:
    """One figure of the report: its file under ``figures/``, how the page shows it, the figure."""

    file: str
    alt: str
    caption: str
    figure: Figure


def _figure(width: float, height: float) -> Figure:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _grid(n: int, legend_entries: int) -> tuple[Figure, list[Axes], int]:
    """A figure of n panels in up to COLUMNS columns, with room below them for the legend they
    share (the same series in every panel: one legend, not one covering each panel's data)."""
    cols = min(COLUMNS, max(1, n))
    rows = math.ceil(n / cols)
    ncol = min(legend_entries, 4 * cols)
    legend = 0.6 + 0.22 * math.ceil(legend_entries / ncol)
    fig = _figure(PANEL[0] * cols, PANEL[1] * rows + legend)
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n]), ncol


def pages(features: Sequence[str], per_page: int | None = None) -> list[list[str]]:
    """Features split into pages of at most ``per_page`` (PER_PAGE), as evenly as that allows:
    7 + 7 reads better than 8 + 6."""
    per_page = per_page or PER_PAGE
    n = len(features)
    count = max(1, math.ceil(n / per_page))
    size = math.ceil(n / count) if n else 0
    return [list(features[i : i + size]) for i in range(0, n, size)] if n else []


def page_name(stem: str, i: int, count: int) -> str:
    """``stem.png`` for a figure of one page, ``stem_p<i>.png`` for page i of several."""
    return f"{stem}.png" if count == 1 else f"{stem}_p{i}.png"


def _mark_boundaries(ax: Axes, boundaries: dict[int, int], label: str = BOUNDARY) -> None:
    """A dashed line at every boundary B_k (k: first sample after it) with one legend entry for
    them all, named just above the panel, in the strip TITLE_PAD keeps free, where no curve
    can hide the name."""
    from matplotlib.transforms import blended_transform_factory

    above = blended_transform_factory(ax.transData, ax.transAxes)
    for i, (k, b) in enumerate(boundaries.items()):
        ax.axvline(b - 0.5, color=BOUNDARY_COLOUR, ls="--", lw=1.1, label=None if i else label)
        ax.text(
            b - 0.5, 1.01, f"B{k}", transform=above, ha="center", va="bottom", color=BOUNDARY_COLOUR
        )


def signals_figures(result: LearnResult, features: Sequence[str]) -> list[Figure]:
    """Figs. 50-55: every trial's episode-normalised feature, their mean, the boundaries; a
    page per PER_PAGE features."""
    nz = result.normalised
    tau = result.chain.tau
    split = pages(features)
    out = []
    for i, names in enumerate(split, 1):
        entries = len(nz.trials) + 2
        fig, axes, ncol = _grid(len(names), entries)
        for ax, feature in zip(axes, names, strict=True):
            mean, trials, period = _curves(result, feature)
            for trial, row in zip(nz.trials, trials, strict=True):
                ax.plot(row, lw=0.8, alpha=0.7, label=trial)
            ax.plot(mean, color="k", lw=2.0, label=MEAN)
            _mark_boundaries(ax, {k: int(b) for k, b in enumerate(nz.boundaries, 1)})
            ax.set_title(feature, pad=TITLE_PAD)
            ax.set_xlabel(time_label(tau))
            ax.set_ylabel(value_label(feature, period))
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=ncol)
        page = f" (page {i} of {len(split)})" if len(split) > 1 else ""
        fig.suptitle(f"Salient features, episode-normalised: trials and their mean{page}")
        out.append(fig)
    return out


def against_motor_figures(result: LearnResult, k: int, features: Sequence[str]) -> list[Figure]:
    """Figs. 56-58: each salient feature of B_k against the motor component that changes there,
    in a span of one window width either side of W_k; a page per PER_PAGE features."""
    bs = result.scores.boundaries[k - 1]
    sel = result.selection
    nz, ex = result.normalised, result.exemplar
    tau = result.chain.tau
    lo = max(0, bs.window[0] - result.scores.width)
    hi = min(len(ex.mean), bs.window[1] + result.scores.width)
    x = np.arange(lo, hi)
    mi = 0 if bs.motor == "v" else 1
    motor = f"{bs.motor} ({MOTOR_UNITS[bs.motor]})"
    split = pages(features)
    out = []
    for i, names in enumerate(split, 1):
        fig, axes, ncol = _grid(len(names), 4)
        twins: list[Axes] = []
        for ax, feature in zip(axes, names, strict=True):
            j = nz.column(feature)
            mean, _, period = _curves(result, feature)
            ax.axvspan(bs.window[0] - 0.5, bs.window[1] - 0.5, color="0.9", label=f"window W{k}")
            ax.plot(x, mean[lo:hi], color="tab:blue", lw=1.6, label="feature: mean of the trials")
            twin = ax.twinx()
            twin.plot(x, ex.motor[lo:hi, mi], color="tab:red", lw=1.4, label=f"mean {bs.motor}")
            twins.append(twin)
            _mark_boundaries(ax, {k: bs.index}, label=f"boundary B{k}")
            twin.set_ylabel(f"mean {motor}", color="tab:red")
            twin.tick_params(axis="y", colors="tab:red")
            role = sel.roles.get((k, feature), "")
            ax.set_title(
                f"{feature}: rho {bs.rho[j]:+.2f}, z* = {int(bs.lag[j]):+d} samples"
                + (f" ({role})" if role else ""),
                pad=TITLE_PAD,
            )
            ax.set_xlabel(time_label(tau))
            ax.set_ylabel(value_label(feature, period), color="tab:blue")
            ax.tick_params(axis="y", colors="tab:blue")
        handles, labels = axes[0].get_legend_handles_labels()
        more, extra = twins[0].get_legend_handles_labels()
        fig.legend(handles + more, labels + extra, loc="outside lower center", ncol=ncol)
        page = f" (page {i} of {len(split)})" if len(split) > 1 else ""
        fig.suptitle(
            f"B{k}: salient features (blue, left axis) against {bs.motor} (red, right axis){page}"
        )
        out.append(fig)
    return out


def consistency_figure(result: LearnResult, k: int) -> Figure:
    """Figs. 98-99 as a horizontal bar chart: CI and VI per window sample of every scored
    feature at B_k, a row per feature so every name is readable; salient ones in bold."""
    bs = result.scores.boundaries[k - 1]
    ok = np.isfinite(bs.ci_per_width)
    names = [n for n, o in zip(result.names, ok, strict=True) if o]
    salient = set(result.selection.salient.get(k, []))
    cfg = result.config.selection
    fig = _figure(7.5, max(PANEL[1] + 1.0, 1.6 + FEATURE_ROW * len(names)))
    ax = fig.subplots()
    y = np.arange(len(names))
    ci, vi = bs.ci_per_width[ok], bs.vi_per_width[ok]
    handles = [
        ax.barh(y - 0.2, ci, 0.4, color="tab:blue", label="CI / |W|"),
        ax.barh(y + 0.2, vi, 0.4, color="tab:orange", label="VI / |W|"),
        ax.axvline(cfg.ci_threshold, color="tab:blue", ls="--", lw=1.2, label="CI threshold"),
        ax.axvline(cfg.vi_threshold, color="tab:orange", ls="--", lw=1.2, label="VI threshold"),
    ]
    from matplotlib.transforms import blended_transform_factory

    left = blended_transform_factory(ax.transAxes, ax.transData)
    for row in np.flatnonzero((ci <= 0) & (vi <= 0)):  # no bar on a log axis: say why
        ax.text(0.01, float(row), "0: every trial on the mean", transform=left, va="center")
    ax.set_yticks(y, names)
    for tick in ax.get_yticklabels():
        if tick.get_text() in salient:
            tick.set_fontweight("bold")
    ax.set_ylim(max(1, len(names)) - 0.5, -0.5)  # the first feature on top
    ax.set_xscale("log")
    ax.grid(axis="x", which="major", color="0.85", lw=0.6)
    ax.set_axisbelow(True)
    ax.set_xlabel("mean deviation from the exemplar per window sample (fraction of norm)")
    ax.set_ylabel(f"candidate feature (bold: salient at B{k})")
    ax.set_title(f"Consistency at B{k} (selection uses {cfg.index.upper()}; lower is steadier)")
    fig.legend(handles=handles, loc="outside upper center", ncol=4)
    return fig


def paths_figure(result: LearnResult) -> Figure | None:
    """Fig. 49: the demonstrated paths, with where each started; None without a pose."""
    fig = _figure(6.5, 6.5)
    ax = fig.subplots()
    drawn = False
    frames = set()
    for name in result.alignment.included:
        sig = result.trials[name].signals
        xy = sig.get("pose", sig.get("odom"))
        frames.add("world (ground truth)" if "pose" in sig else "odom")
        if xy is None:
            continue
        (line,) = ax.plot(xy[:, 0], xy[:, 1], lw=1.2, label=name)
        ax.plot(*xy[0, :2], marker="o", ms=5, color=line.get_color(), ls="none")
        drawn = True
    if not drawn:
        return None
    ax.plot([], [], marker="o", ms=5, color="0.3", ls="none", label="start")
    frame = ", ".join(sorted(frames))
    ax.set(title=f"Demonstrated paths ({frame} frame)", xlabel="x (m)", ylabel="y (m)",
           aspect="equal")  # fmt: skip
    ax.legend(loc="best")
    return fig


def report_figures(result: LearnResult) -> Iterator[ReportFigure]:
    """Every figure of the report, in the page's order, built one at a time."""
    import matplotlib

    with matplotlib.rc_context(STYLE):
        fig = paths_figure(result)
    if fig is not None:
        yield ReportFigure(
            "paths.png",
            "demonstrated paths",
            "The demonstrated paths, a colour per trial, a dot where each started.",
            fig,
        )
    sel = result.selection
    for bs in result.scores.boundaries:
        with matplotlib.rc_context(STYLE):
            fig = consistency_figure(result, bs.k)
        yield ReportFigure(
            f"consistency_b{bs.k}.png",
            f"consistency at B{bs.k}",
            f"Consistency at B{bs.k}: each scored feature's CI and VI per window sample (log "
            "scale) against the thresholds; salient features in bold.",
            fig,
        )
        names = sel.salient.get(bs.k, [])
        with matplotlib.rc_context(STYLE):
            figs = against_motor_figures(result, bs.k, names) if names else []
        for i, fig in enumerate(figs, 1):
            part = f", page {i} of {len(figs)}" if len(figs) > 1 else ""
            yield ReportFigure(
                page_name(f"salient_b{bs.k}", i, len(figs)),
                f"salient features at B{bs.k}{part}",
                f"Salient features at B{bs.k}{part}: the exemplar of each (blue, left axis) "
                f"against the mean {bs.motor} (red, right axis) around the window (grey).",
                fig,
            )
    salient = sorted({n for names in sel.salient.values() for n in names})
    with matplotlib.rc_context(STYLE):
        figs = signals_figures(result, salient) if salient else []
    for i, fig in enumerate(figs, 1):
        part = f", page {i} of {len(figs)}" if len(figs) > 1 else ""
        yield ReportFigure(
            page_name("signals", i, len(figs)),
            f"episode-normalised salient features{part}",
            f"Episode-normalised salient features{part}: every trial (thin), their mean "
            "(black) and the episode boundaries (dashed, named B1, B2, ... above each panel).",
            fig,
        )


def sensors_section(result: LearnResult) -> list[str]:
    """Which sensors the trials' robot has, and which candidate features they gave."""
    from sequencer.learn.pipeline import trial_layout

    first = next(iter(result.trials.values()), None)
    if first is None:
        return []
    layout = trial_layout(first)
    robot = first.metadata.get("robot", "")
    md = ["## Sensors and candidate features", ""]
    md += [f"Robot `{robot}`." if robot else "Robot: not named by the recordings.", ""]
    md += ["| sensor | what it gives | candidate features |", "|---|---|---|"]
    prefixes = {"camera": ("hue.", "saturation", "brightness", "edges."), "compass": ("compass",)}
    for name, what in layout.sensors().items():
        starts = prefixes.get(name, (f"{name}.",))
        feats = [n for n in result.names if n.startswith(starts)]
        md.append(f"| {name} | {what} | {len(feats)}: {', '.join(feats)} |")
    absent = [s for s in ("laser", "sonar", "odom", "dmu", "compass", "camera")
              if s not in layout.sensors()]  # fmt: skip
    md += ["", f"Absent: {', '.join(absent) or 'none'}; {len(result.names)} candidates.", ""]
    return md


def _svg_figures(
    result: LearnResult, folder: Path, progress: Callable[[int, int, str], None] | None
) -> list[str]:
    """The figures written as SVG; the page's lines linking them."""
    from sequencer.learn.report_svg import report_figures as svg_figures

    built = list(svg_figures(result))
    md: list[str] = []
    for i, f in enumerate(built, 1):
        (folder / f.file).write_text(f.svg, encoding="utf-8")
        md += [f"![{f.alt}](figures/{f.file})", "", f"*{f.caption}*", ""]
        if progress is not None:
            progress(i, len(built), f.file)
    return md


_SAVING: list[tuple[Figure, Path]] = []  # the figures a forked saver inherits


def _save_one(i: int) -> str:
    fig, path = _SAVING[i]
    fig.savefig(path, dpi=fig.dpi)
    return path.name


def save_figures(
    figures: Sequence[ReportFigure],
    folder: Path,
    progress: Callable[[int, int, str], None] | None = None,
) -> None:
    """Save every figure under ``folder``, on as many cores as there are (forked savers that
    inherit the built figures, so nothing is pickled; one process where fork is not available).
    Drawing text is most of a report's time, and each figure is drawn on its own.

    Args:
        figures: what :func:`report_figures` built.
        folder: where the files go.
        progress: hears ``(done, total, file)`` as each file is written.
    """
    import multiprocessing
    import os

    jobs = [(f.figure, folder / f.file) for f in figures]
    total = len(jobs)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    workers = min(cores, total)
    if workers < 2 or "fork" not in multiprocessing.get_all_start_methods():
        for i in range(total):
            name = _save_one_of(jobs, i)
            if progress is not None:
                progress(i + 1, total, name)
        return
    _SAVING[:] = jobs
    try:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            # the costliest first, so the last one finishing is a short one
            order = sorted(range(total), key=lambda i: -len(jobs[i][0].axes))
            for done, name in enumerate(pool.imap_unordered(_save_one, order), 1):
                if progress is not None:
                    progress(done, total, name)
    finally:
        _SAVING.clear()


def _save_one_of(jobs: list[tuple[Figure, Path]], i: int) -> str:
    fig, path = jobs[i]
    fig.savefig(path, dpi=fig.dpi)
    return path.name


def write_report(
    result: LearnResult,
    out: str | Path,
    progress: Callable[[int, int, str], None] | None = None,
    figures: str = "svg",
) -> Path:
    """Figures under ``out/figures`` and ``out/report.md``; returns the report's path.

    Args:
        result: what was learned.
        out: the model folder.
        progress: hears ``(done, total, file)`` after each figure is saved.
        figures: ``svg``, drawn directly (:mod:`.report_svg`, fast), or ``png`` through
            matplotlib (pages of at most PER_PAGE panels).

    Returns:
        The path of ``report.md``.
    """
    out = Path(out)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    sel, sc = result.selection, result.scores
    md = ["# Learned route", ""]
    chain = result.chain
    md += [
        f"World `{chain.world}`, route `{chain.route}`, tau {chain.tau:.4g} s; trials "
        f"{', '.join(result.alignment.included)}.",
        "",
    ]
    if result.alignment.excluded:
        md += (
            ["Excluded:", ""]
            + [f"- `{t}`: {why}" for t, why in result.alignment.excluded.items()]
            + [""]
        )
    if result.notes:
        md += ["Notes:", ""] + [f"- {n}" for n in result.notes] + [""]
    md += sensors_section(result)
    md += [
        "## Chain",
        "",
        "| state | motion | behaviour | duration s (mean/max) | "
        "distance m (mean/max) | precursors | ends on |",
        "|---|---|---|---|---|---|---|",
    ]
    for node in chain.nodes:
        params = ", ".join(f"{k}={v:g}" for k, v in node.params.items())
        md.append(
            f"| {node.name} | {node.label} | {node.behavior}({params}) | "
            f"{node.duration.mean:.1f}/{node.duration.max:.1f} | "
            f"{node.distance.mean:.2f}/{node.distance.max:.2f} | "
            f"{', '.join(node.precursors) or '-'} | {', '.join(node.ends_on) or '-'} |"
        )
    md += [
        "",
        "## Salient features per boundary",
        "",
        "| B | feature | CI/|W| | VI/|W| | rho | z* | role | unique | trigger form, level |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for bs in sc.boundaries:
        for n in sel.salient.get(bs.k, []):
            j = sc.names.index(n)
            u = sel.uniqueness.get((bs.k, n))
            trig = (
                "-"
                if u is None
                else (
                    f"{u.spec.form} {u.spec.direction} {u.spec.level:.4g}"
                    + ("" if u.unique else f" (fires early in {', '.join(u.false_fires)})")
                )
            )
            md.append(
                f"| {bs.k} | {n} | {bs.ci_per_width[j]:.3f} | {bs.vi_per_width[j]:.3f} | "
                f"{bs.rho[j]:+.2f} | {int(bs.lag[j])} | {sel.roles[(bs.k, n)]} | "
                f"{'-' if u is None else u.unique} | {trig} |"
            )
    md += ["", "Every score of every feature: [scores.csv](scores.csv).", "", "## Figures", ""]
    if figures == "png":
        built = list(report_figures(result))
        for f in built:
            md += [f"![{f.alt}](figures/{f.file})", "", f"*{f.caption}*", ""]
        save_figures(built, figs, progress)
    else:
        md += _svg_figures(result, figs, progress)
    path = out / "report.md"
    path.write_text("\n".join(md))
    return path
