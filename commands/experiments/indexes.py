"""CI (L1) against VI (L2), thesis Figs. 98-99: do the two consistency indexes agree?

For every scored feature at every boundary of a model, both indexes per window sample, side by
side in one figure per model; their agreement as Spearman's rank correlation per boundary and
pooled, and as the overlap (Jaccard) of the salient sets that selection with either index gives
at its own threshold. The thesis found "compatible results"; we say how compatible.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import spearmanr

from commands.experiments.outdoor import campus_model
from commands.experiments.routes import route_model
from commands.experiments.workspace import Workspace
from sequencer.learn.select import SelectionConfig, salient_mask


def agreement(result: Any) -> dict[str, Any]:
    """Spearman rho of CI vs VI per boundary and pooled, and the salient sets' Jaccard index."""
    names = result.scores.names
    per: dict[str, float] = {}
    pooled_ci, pooled_vi = [], []
    ci_sel: set[tuple[int, str]] = set()
    vi_sel: set[tuple[int, str]] = set()
    cfg = result.config.selection
    for bs in result.scores.boundaries:
        ok = np.isfinite(bs.ci_per_width) & np.isfinite(bs.vi_per_width)
        rho = spearmanr(bs.ci_per_width[ok], bs.vi_per_width[ok]).statistic
        per[str(bs.k)] = round(float(rho), 4)
        pooled_ci.extend(bs.ci_per_width[ok])
        pooled_vi.extend(bs.vi_per_width[ok])
        for index, into in (("ci", ci_sel), ("vi", vi_sel)):
            mask = salient_mask(bs, SelectionConfig(**{**cfg.__dict__, "index": index}))
            into.update((bs.k, n) for n, m in zip(names, mask, strict=True) if m)
    union = ci_sel | vi_sel
    return {
        "spearman": per,
        "spearman_pooled": round(float(spearmanr(pooled_ci, pooled_vi).statistic), 4),
        "salient_ci": len(ci_sel),
        "salient_vi": len(vi_sel),
        "jaccard": round(len(ci_sel & vi_sel) / len(union), 4) if union else 1.0,
    }


def plot(result: Any, title: str, path: Path) -> Path:
    """One row per boundary: CI / |W| and VI / |W| for every scored feature, side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = result.scores.names
    bounds = result.scores.boundaries
    x = np.arange(len(names))
    fig, axes = plt.subplots(len(bounds), 2, figsize=(14, 2.4 * len(bounds)), squeeze=False)
    cfg = result.config.selection
    for row, bs in zip(axes, bounds, strict=True):
        for ax, values, label, thr in (
            (row[0], bs.ci_per_width, "CI / |W|", cfg.ci_threshold),
            (row[1], bs.vi_per_width, "VI / |W|", cfg.vi_threshold),
        ):
            v = np.where(np.isfinite(values), values, 0.0)
            ax.bar(x, v, color=np.where(v < thr, "tab:blue", "0.6"), width=0.8)
            ax.axhline(thr, color="tab:red", lw=0.8, ls="--")
            ax.set_ylim(0, max(4 * thr, 1e-3))
            ax.set_ylabel(f"B{bs.k} {label}", fontsize=8)
            ax.set_xticks(x)
            ax.set_xticklabels(names, rotation=90, fontsize=5)
    axes[0, 0].set_title(f"{title}: CI (L1), eq. 8.1")
    axes[0, 1].set_title(f"{title}: VI (L2), eq. 8.2")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def run(ws: Workspace) -> dict[str, Any]:
    models = {
        "fgh3 route 1": route_model(ws, "fgh3", "route1"),
        "campus sidewalk": campus_model(ws),
    }
    rows, figures, summary = [], [], {}
    for label, model in models.items():
        a = agreement(model.result)
        summary[label] = a
        fig = plot(model.result, label, ws.out / "figures" / f"indexes_{model.name}.png")
        figures.append(ws.relative(fig))
        per = ", ".join(f"B{k} {v:.2f}" for k, v in a["spearman"].items())
        rows.append(
            [
                f"{label}: Spearman CI vs VI",
                "compatible",
                f"{a['spearman_pooled']:.3f} pooled ({per})",
            ]
        )
        rows.append(
            [
                f"{label}: salient sets CI / VI (Jaccard)",
                "-",
                f"{a['salient_ci']} / {a['salient_vi']} ({a['jaccard']:.2f})",
            ]
        )
    return {
        "title": "Consistency indexes: CI (L1) vs VI (L2), thesis Figs. 98-99",
        "rows": rows,
        "figures": figures,
        "notes": ["per-window-sample indexes; CI threshold 0.2, VI threshold 0.25 (the defaults)"],
        "summary": summary,
    }
