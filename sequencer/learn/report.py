"""The learning report: the thesis's figures (Agg) and a Markdown page that links them.

* ``signals.png``: every salient feature, episode-normalised, of every trial, their mean, and the
  boundaries (thesis Figs. 50-55), a panel per feature;
* ``salient_b<k>.png``: each salient feature of B_k against the motor component that changes
  there, in a span around its window (Figs. 56-58);
* ``consistency_b<k>.png``: CI and VI per sample of every scored feature at B_k (Figs. 98-99);
* ``paths.png``: the demonstrated paths from ``pose`` (or ``odom``), Fig. 49.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def _grid(n: int, width: float = 4.0, height: float = 2.2):
    cols = min(3, max(1, n))
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def _signals(result: Any, features: list[str], path: Path) -> None:
    """Figs. 50-55: every trial's episode-normalised feature, their mean, the boundaries."""
    nz, ex = result.normalised, result.exemplar
    fig, axes = _grid(len(features))
    for ax, feature in zip(axes, features, strict=True):
        j = nz.column(feature)
        ax.plot(nz.data[:, :, j].T, lw=0.7, alpha=0.6)
        ax.plot(ex.mean[:, j], "k", lw=1.8)
        for b in nz.boundaries:
            ax.axvline(b - 0.5, color="r", ls="--", lw=0.8)
        ax.set_title(feature, fontsize=8)
        ax.tick_params(labelsize=6)
    fig.suptitle("Episode-normalised trials (thin) and their mean (black)", fontsize=9)
    fig.subplots_adjust(hspace=0.5, wspace=0.25)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _against_motor(result: Any, k: int, features: list[str], path: Path) -> None:
    """Figs. 56-58: each salient feature of B_k against the motor component that changes."""
    bs = result.scores.boundaries[k - 1]
    nz, ex = result.normalised, result.exemplar
    lo = max(0, bs.window[0] - result.scores.width)
    hi = min(len(ex.mean), bs.window[1] + result.scores.width)
    x = np.arange(lo, hi)
    mi = 0 if bs.motor == "v" else 1
    fig, axes = _grid(len(features))
    for ax, feature in zip(axes, features, strict=True):
        j = nz.column(feature)
        ax.plot(x, ex.mean[lo:hi, j], "b")
        ax.axvspan(bs.window[0] - 0.5, bs.window[1] - 0.5, color="0.9")
        ax2 = ax.twinx()
        ax2.plot(x, ex.motor[lo:hi, mi], "r")
        ax.set_title(f"{feature}: rho {bs.rho[j]:+.2f}, z* {int(bs.lag[j])}", fontsize=8)
        ax.tick_params(labelsize=6)
        ax2.tick_params(labelsize=6, colors="r")
    fig.suptitle(f"B{k}: salient features (blue) against {bs.motor} (red)", fontsize=9)
    fig.subplots_adjust(hspace=0.5, wspace=0.35)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _consistency(result: Any, k: int, path: Path) -> None:
    bs = result.scores.boundaries[k - 1]
    ok = np.isfinite(bs.ci_per_width)
    names = [n for n, o in zip(result.names, ok, strict=True) if o]
    fig, ax = plt.subplots(figsize=(max(6, 0.12 * len(names)), 3.5))
    x = np.arange(len(names))
    ax.bar(x - 0.2, bs.ci_per_width[ok], 0.4, label="CI / |W|")
    ax.bar(x + 0.2, bs.vi_per_width[ok], 0.4, label="VI / |W|")
    cfg = result.config.selection
    ax.axhline(cfg.ci_threshold, color="C0", ls="--", lw=1)
    ax.axhline(cfg.vi_threshold, color="C1", ls="--", lw=1)
    ax.set_xticks(x, names, rotation=90, fontsize=6)
    ax.set_yscale("log")
    ax.set(title=f"Consistency at B{k}")
    ax.legend(fontsize=7)
    fig.subplots_adjust(bottom=0.35)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _paths(result: Any, path: Path) -> bool:
    fig, ax = plt.subplots(figsize=(5, 5))
    drawn = False
    for name in result.alignment.included:
        sig = result.trials[name].signals
        xy = sig.get("pose", sig.get("odom"))
        if xy is None:
            continue
        ax.plot(xy[:, 0], xy[:, 1], lw=1, label=name)
        drawn = True
    ax.set(title="Demonstrated paths", xlabel="x (m)", ylabel="y (m)", aspect="equal")
    ax.legend(fontsize=6)
    fig.tight_layout()
    if drawn:
        fig.savefig(path, dpi=90)
    plt.close(fig)
    return drawn


def write_report(result: Any, out: str | Path) -> Path:
    """Figures under ``out/figures`` and ``out/report.md``; returns the report's path."""
    out = Path(out)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    sel, sc = result.selection, result.scores
    salient = sorted({n for names in sel.salient.values() for n in names})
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
    md += [
        "## Chain",
        "",
        "| state | motion | behaviour | duration s (mean/max) | "
        "distance m (mean/max) | precursors | ends on |",
        "|---|---|---|---|---|---|---|",
    ]
    for n in chain.nodes:
        params = ", ".join(f"{k}={v:g}" for k, v in n.params.items())
        md.append(
            f"| {n.name} | {n.label} | {n.behavior}({params}) | {n.duration.mean:.1f}/"
            f"{n.duration.max:.1f} | {n.distance.mean:.2f}/{n.distance.max:.2f} | "
            f"{', '.join(n.precursors) or '-'} | {', '.join(n.ends_on) or '-'} |"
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
    if _paths(result, figs / "paths.png"):
        md += ["![demonstrated paths](figures/paths.png)", ""]
    for bs in sc.boundaries:
        f = figs / f"consistency_b{bs.k}.png"
        _consistency(result, bs.k, f)
        md += [f"![consistency at B{bs.k}](figures/{f.name})", ""]
        names = sel.salient.get(bs.k, [])
        if names:
            f = figs / f"salient_b{bs.k}.png"
            _against_motor(result, bs.k, names, f)
            md += [f"![salient features at B{bs.k}](figures/{f.name})", ""]
    if salient:
        _signals(result, salient, figs / "signals.png")
        md += ["![episode-normalised salient features](figures/signals.png)", ""]
    path = out / "report.md"
    path.write_text("\n".join(md))
    return path
