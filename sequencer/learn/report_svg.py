"""The learning report's figures drawn straight to SVG: the same four kinds as :mod:`.report`
(paths, consistency at each boundary, salient features against the motor change, the episode-
normalised signals), in milliseconds instead of seconds.

Matplotlib spends most of a report's time laying out and rasterising tick labels; these
figures are a few hundred lines and polylines of text, written as they are computed. Each
figure is an :class:`SvgFigure` (its file name, the page's caption and the SVG text), and every
axis carries its unit, every series its legend entry, as the PNG figures do.
"""

from __future__ import annotations

import html
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from sequencer.learn.report_curves import MEAN, _curves, time_label, value_label
from sequencer.learn.units import MOTOR_UNITS

if TYPE_CHECKING:
    from sequencer.learn.pipeline import LearnResult

PANEL_W, PANEL_H = 520.0, 330.0  # px of one panel's cell, plot area and labels
PLOT = (70.0, 44.0, 64.0, 52.0)  # px inside a cell: left, top, right, bottom margins
COLUMNS = 2
PALETTE = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
)
BLUE, RED, GREY = "#1f77b4", "#d62728", "#4d4d4d"
FONT = 'font-family="DejaVu Sans, Helvetica, Arial, sans-serif"'


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    """Round values (1, 2 or 5 times a power of ten apart) from ``lo`` to ``hi``."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo] if math.isfinite(lo) else []
    raw = (hi - lo) / n
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1.0, 2.0, 5.0, 10.0) if m * power >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    return [round(first + i * step, 12) for i in range(int((hi - first) / step + 1e-9) + 1)]


def _label(v: float) -> str:
    return f"{v:.4g}".replace("-", "\u2212")


@dataclass
class Panel:
    """One plot area of a figure: data to pixels, and the marks drawn in it."""

    x0: float
    y0: float
    w: float
    h: float
    xlim: tuple[float, float]
    ylim: tuple[float, float]
    xlog: bool = False
    parts: list[str] = field(default_factory=list)

    def sx(self, x: np.ndarray | float) -> np.ndarray:
        lo, hi = self.xlim
        if self.xlog:
            x, lo, hi = np.log10(np.maximum(x, 1e-300)), math.log10(lo), math.log10(hi)
        return self.x0 + (np.asarray(x, dtype=float) - lo) / ((hi - lo) or 1.0) * self.w

    def sy(self, y: np.ndarray | float, ylim: tuple[float, float] | None = None) -> np.ndarray:
        lo, hi = ylim or self.ylim
        return self.y0 + self.h - (np.asarray(y, dtype=float) - lo) / ((hi - lo) or 1.0) * self.h

    def line(
        self,
        x: np.ndarray,
        y: np.ndarray,
        colour: str,
        width: float = 1.2,
        dash: str = "",
        opacity: float = 1.0,
        ylim: tuple[float, float] | None = None,
    ) -> None:
        px, py = self.sx(x), self.sy(y, ylim)
        ok = np.isfinite(px) & np.isfinite(py)
        pts = " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(px[ok], py[ok], strict=True))
        extra = f' stroke-dasharray="{dash}"' if dash else ""
        self.parts.append(
            f'<polyline class="series" points="{pts}" fill="none" '
            f'stroke="{colour}" stroke-width="{width}" opacity="{opacity}"{extra}/>'
        )

    def vline(self, x: float, colour: str, dash: str = "5 3", name: str = "") -> None:
        px = float(self.sx(x))
        self.parts.append(
            f'<line x1="{px:.1f}" y1="{self.y0:.1f}" x2="{px:.1f}" '
            f'y2="{self.y0 + self.h:.1f}" stroke="{colour}" stroke-width="1.1" '
            f'stroke-dasharray="{dash}"/>'
        )
        if name:
            self.parts.append(
                f'<text class="boundary" x="{px:.1f}" y="{self.y0 - 4:.1f}" '
                f'text-anchor="middle" font-size="11" fill="{colour}">'
                f"{_e(name)}</text>"
            )

    def span(self, a: float, b: float, colour: str = "#e5e5e5") -> None:
        pa, pb = float(self.sx(a)), float(self.sx(b))
        self.parts.append(
            f'<rect x="{pa:.1f}" y="{self.y0:.1f}" width="{max(pb - pa, 1):.1f}" '
            f'height="{self.h:.1f}" fill="{colour}"/>'
        )

    def dot(self, x: float, y: float, colour: str) -> None:
        self.parts.append(
            f'<circle cx="{float(self.sx(x)):.1f}" cy="{float(self.sy(y)):.1f}" '
            f'r="4" fill="{colour}"/>'
        )

    def frame(
        self, xlabel: str, ylabel: str, title: str = "", ycolour: str = "#222", yticks: bool = True
    ) -> str:
        """The axes: box, ticks and their labels, the axis names and the title."""
        y1 = self.y0 + self.h
        out = [
            f'<rect x="{self.x0:.1f}" y="{self.y0:.1f}" width="{self.w:.1f}" '
            f'height="{self.h:.1f}" fill="none" stroke="#333"/>'
        ]
        xt = (
            [
                10.0**p
                for p in range(
                    math.floor(math.log10(self.xlim[0])), math.ceil(math.log10(self.xlim[1])) + 1
                )
            ]
            if self.xlog
            else ticks(*self.xlim)
        )
        for v in xt:
            if not self.xlim[0] <= v <= self.xlim[1]:
                continue
            px = float(self.sx(v))
            out.append(
                f'<line x1="{px:.1f}" y1="{y1:.1f}" x2="{px:.1f}" y2="{y1 + 4:.1f}" '
                f'stroke="#333"/><text class="tick" x="{px:.1f}" y="{y1 + 16:.1f}" '
                f'text-anchor="middle" font-size="10">{_label(v)}</text>'
            )
        if yticks:
            out.append(self._yticks(self.x0, self.ylim, ycolour, "end", -6))
        out.append(
            f'<text class="xlabel" x="{self.x0 + self.w / 2:.1f}" y="{y1 + 34:.1f}" '
            f'text-anchor="middle" font-size="11">{_e(xlabel)}</text>'
        )
        if ylabel:
            out.append(
                f'<text class="ylabel" transform="translate({self.x0 - 52:.1f} '
                f'{self.y0 + self.h / 2:.1f}) rotate(-90)" text-anchor="middle" '
                f'font-size="11" fill="{ycolour}">{_e(ylabel)}</text>'
            )
        if title:
            out.append(
                f'<text class="title" x="{self.x0 + self.w / 2:.1f}" '
                f'y="{self.y0 - 20:.1f}" text-anchor="middle" font-size="12" '
                f'font-weight="bold">{_e(title)}</text>'
            )
        return "".join(out)

    def right_axis(self, ylim: tuple[float, float], label: str, colour: str) -> str:
        x1 = self.x0 + self.w
        return self._yticks(x1, ylim, colour, "start", 6) + (
            f'<text class="ylabel right" transform="translate({x1 + 52:.1f} '
            f'{self.y0 + self.h / 2:.1f}) rotate(90)" text-anchor="middle" font-size="11" '
            f'fill="{colour}">{_e(label)}</text>'
        )

    def _yticks(
        self, x: float, ylim: tuple[float, float], colour: str, anchor: str, off: float
    ) -> str:
        out = []
        for v in ticks(*ylim):
            py = float(self.sy(v, ylim))
            out.append(
                f'<line x1="{x:.1f}" y1="{py:.1f}" x2="{x + (4 if off > 0 else -4):.1f}" '
                f'y2="{py:.1f}" stroke="{colour}"/><text class="tick" x="{x + off:.1f}" '
                f'y="{py + 3.5:.1f}" text-anchor="{anchor}" font-size="10" '
                f'fill="{colour}">{_label(v)}</text>'
            )
        return "".join(out)

    def svg(self) -> str:
        return "".join(self.parts)


@dataclass(frozen=True)
class SvgFigure:
    """One figure of the report: its file under ``figures/``, how the page shows it, the SVG."""

    file: str
    alt: str
    caption: str
    svg: str


def _limits(values: np.ndarray, pad: float = 0.05) -> tuple[float, float]:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return 0.0, 1.0
    lo, hi = float(v.min()), float(v.max())
    if hi - lo < 1e-12:
        lo, hi = lo - 0.5, hi + 0.5
    margin = (hi - lo) * pad
    return lo - margin, hi + margin


def _document(width: float, height: float, title: str, body: str, legend: str) -> str:
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
        f'viewBox="0 0 {width:.0f} {height:.0f}" {FONT}><rect width="100%" height="100%" '
        f'fill="#fff"/><text class="suptitle" x="{width / 2:.0f}" y="20" '
        f'text-anchor="middle" font-size="13">{_e(title)}</text>{body}{legend}</svg>'
    )


def _legend(entries: Sequence[tuple[str, str, float, str]], y: float, width: float) -> str:
    """Entries (label, colour, line width, dash) in rows across the figure's foot."""
    out, x, per_row = [], 20.0, max(1, int((width - 40) // 230))
    for i, (label, colour, lw, dash) in enumerate(entries):
        row, col = divmod(i, per_row)
        x, yy = 20.0 + col * 230.0, y + row * 18.0
        extra = f' stroke-dasharray="{dash}"' if dash else ""
        out.append(
            f'<g class="legend-entry"><line x1="{x:.0f}" y1="{yy:.0f}" x2="{x + 26:.0f}" '
            f'y2="{yy:.0f}" stroke="{colour}" stroke-width="{lw}"{extra}/><text '
            f'x="{x + 32:.0f}" y="{yy + 4:.0f}" font-size="11">{_e(label)}</text></g>'
        )
    return "".join(out)


def _legend_height(n: int, width: float) -> float:
    per_row = max(1, int((width - 40) // 230))
    return 18.0 * math.ceil(n / per_row) + 16.0


def _grid(n: int) -> tuple[int, int, float]:
    cols = min(COLUMNS, max(1, n))
    rows = math.ceil(n / cols)
    return cols, rows, cols * PANEL_W


def _cell(i: int, cols: int, top: float = 30.0) -> tuple[float, float, float, float]:
    row, col = divmod(i, cols)
    left, ptop, right, bottom = PLOT
    return (
        col * PANEL_W + left,
        top + row * PANEL_H + ptop,
        PANEL_W - left - right,
        PANEL_H - ptop - bottom,
    )


def paths_figure(result: LearnResult) -> SvgFigure | None:
    """Fig. 49: the demonstrated paths, a dot where each started; None without a pose."""
    paths = []
    for name in result.alignment.included:
        sig = result.trials[name].signals
        xy = sig.get("pose", sig.get("odom"))
        if xy is not None and len(xy):
            paths.append((name, np.asarray(xy, dtype=float)[:, :2]))
    if not paths:
        return None
    pts = np.vstack([p for _, p in paths])
    (xlo, xhi), (ylo, yhi) = _limits(pts[:, 0]), _limits(pts[:, 1])
    side = max(xhi - xlo, yhi - ylo)
    cx, cy = (xlo + xhi) / 2, (ylo + yhi) / 2
    size = 560.0
    panel = Panel(
        80.0, 40.0, size, size, (cx - side / 2, cx + side / 2), (cy - side / 2, cy + side / 2)
    )
    entries = []
    for i, (name, xy) in enumerate(paths):
        colour = PALETTE[i % len(PALETTE)]
        panel.line(xy[:, 0], xy[:, 1], colour, 1.3)
        panel.dot(xy[0, 0], xy[0, 1], colour)
        entries.append((name, colour, 2.0, ""))
    entries.append(("start (dot)", GREY, 2.0, "1 3"))
    width = size + 140.0
    body = panel.frame("x (m)", "y (m)") + panel.svg()
    legend = _legend(entries, 40.0 + size + 58.0, width)
    height = 40.0 + size + 58.0 + _legend_height(len(entries), width)
    return SvgFigure(
        "paths.svg",
        "demonstrated paths",
        "The demonstrated paths, a colour per trial, a dot where each started.",
        _document(width, height, "Demonstrated paths", body, legend),
    )


def consistency_figure(result: LearnResult, k: int) -> SvgFigure:
    """Figs. 98-99: CI and VI per window sample of every scored feature at B_k, a row each."""
    bs = result.scores.boundaries[k - 1]
    ok = np.isfinite(bs.ci_per_width)
    names = [n for n, o in zip(result.names, ok, strict=True) if o]
    salient = set(result.selection.salient.get(k, []))
    cfg = result.config.selection
    ci, vi = bs.ci_per_width[ok], bs.vi_per_width[ok]
    row = 18.0
    left, top = 230.0, 44.0
    width, plot_w = 820.0, 540.0
    values = np.concatenate([ci, vi, [cfg.ci_threshold, cfg.vi_threshold]])
    positive = values[np.isfinite(values) & (values > 0)]
    lo = 10.0 ** math.floor(math.log10(positive.min())) if positive.size else 1e-3
    hi = 10.0 ** math.ceil(math.log10(positive.max())) if positive.size else 1.0
    panel = Panel(
        left,
        top,
        plot_w,
        row * max(1, len(names)),
        (lo, max(hi, lo * 10)),
        (len(names) - 0.5, -0.5),
        xlog=True,
    )
    for i, name in enumerate(names):
        y = float(panel.sy(i))
        for value, colour, dy in ((ci[i], BLUE, -4.0), (vi[i], "#ff7f0e", 4.0)):
            if value > 0:
                x1 = float(panel.sx(value))
                panel.parts.append(
                    f'<rect x="{left:.1f}" y="{y + dy - 3.5:.1f}" '
                    f'width="{max(x1 - left, 0.5):.1f}" height="7" fill="{colour}"/>'
                )
        weight = ' font-weight="bold"' if name in salient else ""
        panel.parts.append(
            f'<text class="feature" x="{left - 8:.1f}" y="{y + 4:.1f}" '
            f'text-anchor="end" font-size="11"{weight}>{_e(name)}</text>'
        )
        if ci[i] <= 0 and vi[i] <= 0:
            panel.parts.append(
                f'<text x="{left + 6:.1f}" y="{y + 4:.1f}" font-size="10">'
                "0: every trial on the mean</text>"
            )
    panel.vline(cfg.ci_threshold, BLUE)
    panel.vline(cfg.vi_threshold, "#ff7f0e")
    frame = panel.frame(
        "mean deviation from the exemplar per window sample (fraction of norm)", "", yticks=False
    )
    ylabel = (
        f'<text class="ylabel" transform="translate(16 {top + panel.h / 2:.1f}) '
        f'rotate(-90)" text-anchor="middle" font-size="11">candidate feature (bold: '
        f"salient at B{k})</text>"
    )
    entries = [
        ("CI / |W|", BLUE, 6.0, ""),
        ("VI / |W|", "#ff7f0e", 6.0, ""),
        ("CI threshold", BLUE, 1.2, "5 3"),
        ("VI threshold", "#ff7f0e", 1.2, "5 3"),
    ]
    foot = top + panel.h + 56.0
    height = foot + _legend_height(len(entries), width)
    title = f"Consistency at B{k} (selection uses {cfg.index.upper()}; lower is steadier)"
    svg = _document(
        width, height, title, frame + ylabel + panel.svg(), _legend(entries, foot, width)
    )
    return SvgFigure(
        f"consistency_b{k}.svg",
        f"consistency at B{k}",
        f"Consistency at B{k}: each scored feature's CI and VI per window sample "
        "(log scale) against the thresholds; salient features in bold.",
        svg,
    )


def against_motor_figure(result: LearnResult, k: int, features: Sequence[str]) -> SvgFigure:
    """Figs. 56-58: each salient feature of B_k against the motor component that changes there,
    a window width either side of W_k."""
    bs = result.scores.boundaries[k - 1]
    ex, nz, sel = result.exemplar, result.normalised, result.selection
    lo = max(0, bs.window[0] - result.scores.width)
    hi = min(len(ex.mean), bs.window[1] + result.scores.width)
    x = np.arange(lo, hi, dtype=float)
    mi = 0 if bs.motor == "v" else 1
    motor = ex.motor[lo:hi, mi]
    mlim = _limits(motor)
    cols, rows, width = _grid(len(features))
    body = []
    for i, feature in enumerate(features):
        j = nz.column(feature)
        mean, _, period = _curves(result, feature)
        panel = Panel(*_cell(i, cols), (lo - 0.5, hi - 0.5), _limits(mean[lo:hi]))
        panel.span(bs.window[0] - 0.5, bs.window[1] - 0.5)
        panel.line(x, mean[lo:hi], BLUE, 1.6)
        panel.line(x, motor, RED, 1.4, ylim=mlim)
        panel.vline(bs.index - 0.5, GREY, name=f"B{k}")
        role = sel.roles.get((k, feature), "")
        title = f"{feature}: rho {bs.rho[j]:+.2f}, z* = {int(bs.lag[j]):+d} samples" + (
            f" ({role})" if role else ""
        )
        body.append(
            panel.svg()
            + panel.frame(time_label(result.chain.tau), value_label(feature, period), title, BLUE)
        )
        body.append(panel.right_axis(mlim, f"mean {bs.motor} ({MOTOR_UNITS[bs.motor]})", RED))
    entries = [
        (f"window W{k}", "#e5e5e5", 8.0, ""),
        ("feature: mean of the trials", BLUE, 1.6, ""),
        (f"boundary B{k}", GREY, 1.1, "5 3"),
        (f"mean {bs.motor}", RED, 1.4, ""),
    ]
    foot = 30.0 + rows * PANEL_H + 10.0
    height = foot + _legend_height(len(entries), width)
    title = f"B{k}: salient features (blue, left axis) against {bs.motor} (red, right axis)"
    return SvgFigure(
        f"salient_b{k}.svg",
        f"salient features at B{k}",
        f"Salient features at B{k}: the exemplar of each (blue, left axis) against "
        f"the mean {bs.motor} (red, right axis) around the window (grey).",
        _document(width, height, title, "".join(body), _legend(entries, foot, width)),
    )


def signals_figure(result: LearnResult, features: Sequence[str]) -> SvgFigure:
    """Figs. 50-55: every trial's episode-normalised feature, their mean, the boundaries."""
    nz = result.normalised
    cols, rows, width = _grid(len(features))
    body = []
    for i, feature in enumerate(features):
        mean, trials, period = _curves(result, feature)
        n = len(mean)
        panel = Panel(
            *_cell(i, cols), (0.0, max(n - 1, 1)), _limits(np.concatenate([mean, trials.ravel()]))
        )
        xs = np.arange(n, dtype=float)
        for t, row in enumerate(trials):
            panel.line(xs, row, PALETTE[t % len(PALETTE)], 0.8, opacity=0.7)
        panel.line(xs, mean, "#000", 2.0)
        for k, b in enumerate(nz.boundaries, 1):
            panel.vline(float(b) - 0.5, GREY, name=f"B{k}")
        body.append(
            panel.svg()
            + panel.frame(time_label(result.chain.tau), value_label(feature, period), feature)
        )
    entries = [(name, PALETTE[t % len(PALETTE)], 1.5, "") for t, name in enumerate(nz.trials)]
    entries += [(MEAN, "#000", 2.0, ""), ("episode boundary", GREY, 1.1, "5 3")]
    foot = 30.0 + rows * PANEL_H + 10.0
    height = foot + _legend_height(len(entries), width)
    title = "Salient features, episode-normalised: trials and their mean"
    return SvgFigure(
        "signals.svg",
        "episode-normalised salient features",
        "Episode-normalised salient features: every trial (thin), their mean "
        "(black) and the episode boundaries (dashed, named B1, B2, ... above each "
        "panel).",
        _document(width, height, title, "".join(body), _legend(entries, foot, width)),
    )


def report_figures(result: LearnResult) -> Iterator[SvgFigure]:
    """Every figure of the report as SVG, in the page's order."""
    paths = paths_figure(result)
    if paths is not None:
        yield paths
    sel = result.selection
    for bs in result.scores.boundaries:
        yield consistency_figure(result, bs.k)
        names = sel.salient.get(bs.k, [])
        if names:
            yield against_motor_figure(result, bs.k, names)
    salient = sorted({n for names in sel.salient.values() for n in names})
    if salient:
        yield signals_figure(result, salient)
