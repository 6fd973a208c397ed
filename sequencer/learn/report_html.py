"""The learned route as one HTML page a person opens: ``report.html`` in the model folder.

The FSM drawn as a diagram (each state with its behaviour, each transition with its guards,
their levels, weights and the evidence that chose them: consistency, correlation with the motor
change and its lag), each boundary's salient features as their exemplar curves against the
motor change around the window, and, once ``ima evaluate`` has run, the evaluation's trials on
the map with the state changes along each path. Everything is inline (SVG and CSS, no script,
no fonts or images fetched), so the page opens the same with no network.

``ima learn`` keeps what the page needs in ``report.json`` beside it, so evaluating later redraws
the page with the trials without learning again; the evaluation's part is ``evaluation.json``,
plain data written by whoever ran the trials (the learner does not know the world's walls).
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sequencer.learn.units import MOTOR_UNITS, feature_unit

if TYPE_CHECKING:
    from sequencer.learn.pipeline import LearnResult

REPORT_HTML = "report.html"
REPORT_DATA = "report.json"
EVALUATION_DATA = "evaluation.json"
CROSS_VALIDATION_DATA = "cross_validation.json"  # ima learn --cross-validate
Json = dict[str, Any]

NODE_W, NODE_H, GAP = 230, 96, 260  # px of the diagram's boxes and the space between them
SPARK_W, SPARK_H = 320, 90


# --- what the page shows, as plain data ------------------------------------------------------


def _num(x: Any, digits: int = 4) -> float | None:
    x = float(x)
    return round(x, digits) if math.isfinite(x) else None


def report_data(result: LearnResult) -> Json:
    """Everything the page draws, JSON-ready, from a learning result."""
    chain, scores, names = result.chain, result.scores, result.names
    ex = result.exemplar
    by_k = {b.k: b for b in scores.boundaries}
    states = [
        {
            "name": n.name,
            "label": n.label,
            "behavior": n.behavior,
            "params": {k: _num(v) for k, v in n.params.items()},
            "duration": _num(n.duration.mean, 2),
            "distance": _num(n.distance.mean, 2),
        }
        for n in chain.nodes
    ]
    transitions = []
    for link in chain.links:
        bs = by_k.get(link.boundary)
        guards = []
        for g in link.guards:
            evidence: Json = {}
            if bs is not None and g.feature in names:
                j = names.index(g.feature)
                evidence = {
                    "ci": _num(bs.ci_per_width[j]),
                    "vi": _num(bs.vi_per_width[j]),
                    "rho": _num(bs.rho[j]),
                    "lag": int(bs.lag[j]),
                }
            guards.append(
                {
                    "feature": g.feature,
                    "unit": feature_unit(g.feature),
                    "form": g.form,
                    "direction": g.direction,
                    "level": _num(g.level),
                    "before": _num(g.before),
                    "after": _num(g.after),
                    "tolerance": _num(g.tolerance),
                    "weight": _num(g.weight),
                    "evidence": evidence,
                }
            )
        transitions.append(
            {
                "source": link.source,
                "dest": link.dest,
                "boundary": link.boundary,
                "vote": _num(link.vote),
                "guards": guards,
            }
        )
    boundaries = []
    for bs in scores.boundaries:
        lo = max(0, bs.window[0] - scores.width)
        hi = min(len(ex.mean), bs.window[1] + scores.width)
        mi = 0 if bs.motor == "v" else 1
        salient = []
        for name in result.selection.salient.get(bs.k, []):
            j = names.index(name)
            salient.append(
                {
                    "feature": name,
                    "unit": feature_unit(name),
                    "curve": [_num(v) for v in ex.mean[lo:hi, j]],
                    "ci": _num(bs.ci_per_width[j]),
                    "rho": _num(bs.rho[j]),
                    "lag": int(bs.lag[j]),
                }
            )
        boundaries.append(
            {
                "k": bs.k,
                "motor": bs.motor,
                "motor_unit": MOTOR_UNITS[bs.motor],
                "span": [lo, hi],
                "window": [int(bs.window[0]), int(bs.window[1])],
                "motor_curve": [_num(v) for v in ex.motor[lo:hi, mi]],
                "salient": salient,
            }
        )
    return {
        "world": chain.world,
        "route": chain.route,
        "tau": chain.tau,
        "trials": list(result.alignment.included),
        "initial": chain.nodes[0].name if chain.nodes else "",
        "accepting": chain.nodes[-1].name if chain.nodes else "",
        "states": states,
        "transitions": transitions,
        "boundaries": boundaries,
    }


def write_report_html(folder: str | Path, result: LearnResult | None = None) -> Path:
    """Write ``report.html`` (and, from a result, ``report.json``) into a model folder; with
    ``evaluation.json`` there, the trials are drawn too."""
    folder = Path(folder)
    if result is not None:
        data = report_data(result)
        (folder / REPORT_DATA).write_text(json.dumps(data, separators=(",", ":")))
    else:
        data = json.loads((folder / REPORT_DATA).read_text())
    evaluation_file = folder / EVALUATION_DATA
    evaluation = json.loads(evaluation_file.read_text()) if evaluation_file.exists() else None
    cv_file = folder / CROSS_VALIDATION_DATA
    cv = json.loads(cv_file.read_text()) if cv_file.exists() else None
    out = folder / REPORT_HTML
    out.write_text(render(data, evaluation, cv), encoding="utf-8")
    return out


# --- the page ----------------------------------------------------------------------------------

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:24px;
color:#1d2330;background:#fff;max-width:1400px}
h1{font-size:22px}h2{font-size:18px;margin-top:32px;border-bottom:1px solid #ccd;padding-bottom:4px}
h3{font-size:15px;margin:18px 0 6px}
.diagram{overflow-x:auto;border:1px solid #dde;border-radius:6px;background:#fafbfe}
.state rect{fill:#e8f0ff;stroke:#3a5ba0;stroke-width:1.5}
.state.accepting rect{stroke-width:4}
.state text{font-size:12px;fill:#1d2330}.state .name{font-weight:700;font-size:14px}
.edge path{fill:none;stroke:#444;stroke-width:1.6}.edge text{font-size:12px;fill:#222}
table{border-collapse:collapse;font-size:13px;margin:6px 0 12px}
th,td{border:1px solid #ccd;padding:3px 8px;text-align:right}th{background:#eef1f8}
td.f,th.f{text-align:left}
.spark{display:inline-block;margin:4px 10px 10px 0;vertical-align:top}
.spark svg{background:#fafbfe;border:1px solid #dde}
.spark .cap{font-size:12px;max-width:320px}
.map svg{background:#fafbfe;border:1px solid #dde}
.legend span{display:inline-block;margin-right:16px;font-size:13px}
.ok{color:#1f6fb4}.miss{color:#c0392b}
"""


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _fmt(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.4g}"
    return _e(x)


def _diagram(data: Json) -> str:
    states = data["states"]
    n = len(states)
    width = 40 + n * NODE_W + max(0, n - 1) * GAP + 40
    height = NODE_H + 150
    x0, y0 = 40, 70
    pos = {s["name"]: (x0 + i * (NODE_W + GAP), y0) for i, s in enumerate(states)}
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" role="img" aria-label="the learned FSM">',
        '<defs><marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="8" '
        'markerHeight="8" orient="auto"><path d="M0,0 L10,5 L0,10 z" fill="#444"/></marker>'
        "</defs>",
    ]
    first = states[0]["name"] if states else None
    if first is not None:
        fx, fy = pos[first]
        parts.append(
            f'<g class="start"><path d="M{fx - 34},{fy + NODE_H / 2} L{fx - 2},{fy + NODE_H / 2}" '
            'stroke="#444" stroke-width="1.6" marker-end="url(#arrow)"/></g>'
        )
    for t in data["transitions"]:
        if t["source"] not in pos or t["dest"] not in pos:
            continue
        sx, sy = pos[t["source"]]
        dx, dy = pos[t["dest"]]
        ax, ay = sx + NODE_W, sy + NODE_H / 2
        bx, by = dx, dy + NODE_H / 2
        label = f"B{t['boundary']}: {len(t['guards'])} guards, vote {_fmt(t['vote'])}"
        names = ", ".join(g["feature"] for g in t["guards"][:2])
        more = f" +{len(t['guards']) - 2} more" if len(t["guards"]) > 2 else ""
        if dx > sx:
            path = f"M{ax},{ay} L{bx - 2},{by}"
            tx, ty = (ax + bx) / 2, ay - 10
        else:  # back edge: an arc under the boxes
            low = sy + NODE_H + 80
            path = (
                f"M{sx + NODE_W / 2},{sy + NODE_H} C{sx},{low} {dx + NODE_W},{low} "
                f"{dx + NODE_W / 2},{dy + NODE_H + 2}"
            )
            tx, ty = (sx + dx + NODE_W) / 2, sy + NODE_H + 70
        parts.append(
            f'<g class="edge" data-source="{_e(t["source"])}" data-dest="{_e(t["dest"])}" '
            f'data-boundary="{t["boundary"]}"><title>{_e(label)}: {_e(names)}{more}</title>'
            f'<path d="{path}" marker-end="url(#arrow)"/>'
            f'<text x="{tx}" y="{ty}" text-anchor="middle">{_e(label)}</text>'
            f'<text x="{tx}" y="{ty + 36}" text-anchor="middle" font-size="11">'
            f"{_e(names)}{more}</text></g>"
        )
    for s in states:
        x, y = pos[s["name"]]
        params = ", ".join(f"{k} {_fmt(v)}" for k, v in s["params"].items())
        cls = "state accepting" if s["name"] == data.get("accepting") else "state"
        parts.append(
            f'<g class="{cls}" data-state="{_e(s["name"])}">'
            f'<rect x="{x}" y="{y}" width="{NODE_W}" height="{NODE_H}" rx="10"/>'
            f'<text class="name" x="{x + 12}" y="{y + 22}">{_e(s["name"])} '
            f"({_e(s['label'])})</text>"
            f'<text x="{x + 12}" y="{y + 44}">{_e(s["behavior"])}({_e(params)})</text>'
            f'<text x="{x + 12}" y="{y + 64}">{_fmt(s["duration"])} s, '
            f"{_fmt(s['distance'])} m on average</text>"
            f"</g>"
        )
    parts.append("</svg>")
    return "".join(parts)


def _guard_table(t: Json) -> str:
    head = (
        '<tr><th class="f">feature</th><th>form</th><th>direction</th><th>level</th>'
        "<th>before</th><th>after</th><th>tolerance</th><th>weight</th><th>CI/width</th>"
        "<th>rho</th><th>lag (samples)</th></tr>"
    )
    rows = []
    for g in t["guards"]:
        ev = g.get("evidence") or {}
        unit = f" ({_e(g['unit'])})" if g.get("unit") else ""
        rows.append(
            f'<tr class="guard" data-feature="{_e(g["feature"])}"><td class="f">'
            f"{_e(g['feature'])}{unit}</td><td>{_e(g['form'])}</td><td>{_e(g['direction'])}</td>"
            f"<td>{_fmt(g['level'])}</td><td>{_fmt(g['before'])}</td><td>{_fmt(g['after'])}</td>"
            f"<td>{_fmt(g['tolerance'])}</td><td>{_fmt(g['weight'])}</td>"
            f"<td>{_fmt(ev.get('ci'))}</td><td>{_fmt(ev.get('rho'))}</td>"
            f"<td>{_fmt(ev.get('lag'))}</td></tr>"
        )
    return (
        f"<h3>{_e(t['source'])} &rarr; {_e(t['dest'])} at boundary B{t['boundary']} "
        f"(fires when the weighted vote reaches {_fmt(t['vote'])})</h3>"
        f'<table class="guards" data-boundary="{t["boundary"]}">{head}{"".join(rows)}</table>'
    )


def _polyline(values: Sequence[float | None], w: float, h: float, pad: float = 6) -> str:
    pts = [(i, v) for i, v in enumerate(values) if v is not None]
    if len(pts) < 2:
        return ""
    ys = [v for _, v in pts]
    lo, hi = min(ys), max(ys)
    span = (hi - lo) or 1.0
    n = max(len(values) - 1, 1)
    return " ".join(
        f"{pad + i / n * (w - 2 * pad):.1f},{h - pad - (v - lo) / span * (h - 2 * pad):.1f}"
        for i, v in pts
    )


def _sparkline(b: Json, s: Json) -> str:
    lo, hi = b["span"]
    n = max(hi - lo - 1, 1)
    wx0 = 6 + (b["window"][0] - lo) / n * (SPARK_W - 12)
    wx1 = 6 + (b["window"][1] - 1 - lo) / n * (SPARK_W - 12)
    feature = _polyline(s["curve"], SPARK_W, SPARK_H)
    motor = _polyline(b["motor_curve"], SPARK_W, SPARK_H)
    unit = f" ({_e(s['unit'])})" if s.get("unit") else ""
    return (
        f'<div class="spark" data-feature="{_e(s["feature"])}">'
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{SPARK_W}" height="{SPARK_H}">'
        f'<rect x="{wx0:.1f}" y="0" width="{max(wx1 - wx0, 2):.1f}" height="{SPARK_H}" '
        'fill="#dfe3ea"/>'
        f'<polyline points="{motor}" fill="none" stroke="#c0392b" stroke-width="1.4"/>'
        f'<polyline points="{feature}" fill="none" stroke="#1f6fb4" stroke-width="2"/>'
        f"</svg><div class='cap'><b>{_e(s['feature'])}</b>{unit}: CI/width {_fmt(s['ci'])}, "
        f"rho {_fmt(s['rho'])}, lag {_fmt(s['lag'])}</div></div>"
    )


def _boundaries(data: Json) -> str:
    out = []
    tau = data.get("tau") or 1.0
    for b in data["boundaries"]:
        lo, hi = b["span"]
        out.append(
            f'<section class="boundary" data-boundary="{b["k"]}"><h3>B{b["k"]}: '
            f"{len(b['salient'])} salient feature(s); the motor change is in "
            f"{_e(b['motor'])} ({_e(b['motor_unit'])})</h3>"
            f"<p>Exemplar (mean of the trials) of each salient feature in blue, the mean "
            f"{_e(b['motor'])} in red (each on its own scale), the boundary window shaded; "
            f"samples {lo} to {hi} of the normalised route ({tau:.3g} s each).</p>"
            + "".join(_sparkline(b, s) for s in b["salient"])
            + "</section>"
        )
    return "".join(out)


def _map(evaluation: Json) -> str:
    walls = np.asarray(evaluation.get("walls", []), dtype=float).reshape(-1, 4)
    paths = [np.asarray(t["trajectory"], dtype=float).reshape(-1, 2)
             for p in evaluation["policies"] for t in p["trials"]]  # fmt: skip
    exemplar = np.asarray(evaluation.get("exemplar_path", []), dtype=float).reshape(-1, 2)
    target = np.asarray([evaluation["target"]], dtype=float)
    pts = [exemplar, target, *paths]  # the route's surroundings; walls beyond are cut off
    allpts = np.vstack([p for p in pts if len(p)])
    lo, hi = allpts.min(axis=0) - 3.0, allpts.max(axis=0) + 3.0
    scale = 700.0 / max(hi[0] - lo[0], hi[1] - lo[1], 1.0)
    w, h = (hi - lo) * scale

    def xy(x: float, y: float) -> str:
        return f"{(x - lo[0]) * scale:.1f},{(hi[1] - y) * scale:.1f}"

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0f}" height="{h:.0f}" '
        f'viewBox="0 0 {w:.0f} {h:.0f}" overflow="hidden">'
    ]
    for x0, y0, x1, y1 in walls:
        a, b = xy(x0, y0).split(","), xy(x1, y1).split(",")
        parts.append(f'<line x1="{a[0]}" y1="{a[1]}" x2="{b[0]}" y2="{b[1]}" stroke="#333" '
                     'stroke-width="2"/>')  # fmt: skip
    if len(exemplar) > 1:
        line = " ".join(xy(*p) for p in exemplar)
        parts.append(f'<polyline class="exemplar" points="{line}" fill="none" stroke="#000" '
                     'stroke-width="2.5" stroke-dasharray="8 5"/>')  # fmt: skip
    tx, ty = evaluation["target"]
    c = xy(tx, ty).split(",")
    radius = float(evaluation.get("radius", 1.5)) * scale
    parts.append(f'<circle cx="{c[0]}" cy="{c[1]}" r="{radius:.1f}" fill="none" '
                 'stroke="#2e8b57" stroke-width="2"/>')  # fmt: skip
    for p in evaluation["policies"]:
        for t in p["trials"]:
            traj = np.asarray(t["trajectory"], dtype=float).reshape(-1, 2)
            colour = "#1f6fb4" if t["success"] else "#c0392b"
            if len(traj) > 1:
                line = " ".join(xy(*q) for q in traj)
                parts.append(
                    f'<polyline class="trial" data-policy="{_e(p["policy"])}" '
                    f'data-success="{str(bool(t["success"])).lower()}" points="{line}" '
                    f'fill="none" stroke="{colour}" stroke-width="1.3" opacity="0.8">'
                    f"<title>{_e(p['policy'])} trial {t['index']}: {_e(t['ending'])}, "
                    f"{_fmt(t['final_error'])} m from the target</title></polyline>"
                )
            for ch in t.get("changes", []):
                if ch.get("x") is None:
                    continue
                q = xy(ch["x"], ch["y"]).split(",")
                parts.append(
                    f'<circle class="change" cx="{q[0]}" cy="{q[1]}" r="4" fill="#f5b041" '
                    f'stroke="#7d5a00"><title>trial {t["index"]} t={_fmt(ch["time"])} s: '
                    f"{_e(ch['previous'])} &rarr; {_e(ch['state'])} ({_e(ch['trigger'])})"
                    "</title></circle>"
                )
    parts.append("</svg>")
    return "".join(parts)


def _evaluation(evaluation: Json) -> str:
    rows = []
    for p in evaluation["policies"]:
        for t in p["trials"]:
            changes = " &rarr; ".join(_e(c["state"]) for c in t.get("changes", []))
            ok = '<span class="ok">yes</span>' if t["success"] else '<span class="miss">no</span>'
            rows.append(
                f'<tr class="trial-row"><td>{_e(p["policy"])}</td><td>{t["index"]}</td>'
                f"<td>{ok}</td><td>{_fmt(t['final_error'])}</td><td>{_e(t['ending'])}</td>"
                f'<td class="f">{changes}</td></tr>'
            )
    summary = ", ".join(
        f"{_e(p['policy'])} {sum(t['success'] for t in p['trials'])}/{len(p['trials'])}"
        for p in evaluation["policies"]
    )
    return (
        f"<h2>Evaluation on {_e(evaluation['world'])}/{_e(evaluation['route'])}</h2>"
        f"<p>{summary} within {_fmt(evaluation.get('radius', 1.5))} m of the target.</p>"
        '<p class="legend"><span class="ok">&#9644; success</span>'
        '<span class="miss">&#9644; failure</span><span>&#9679; a state change</span>'
        "<span>- - mean demonstration</span><span>&#9711; target</span></p>"
        f'<div class="map">{_map(evaluation)}</div>'
        '<table class="trials"><tr><th>policy</th><th>trial</th><th>success</th>'
        '<th>final m</th><th>ended</th><th class="f">states</th></tr>' + "".join(rows) + "</table>"
    )


def _cross_validation(cv: Json) -> str:
    """Leave-one-out: where each boundary fired on the trial left out, against the operator."""
    rows = "".join(
        f"<tr><td>{_e(b['boundary'])}</td><td>{len(b['errors_m'])}</td>"
        f"<td class='f'>{_e(', '.join(f'{e:+.2f}' for e in b['errors_m']))}</td></tr>"
        for b in cv["boundaries"]
    )
    ends = ", ".join(f"{e:+.2f}" for e in cv.get("end_error_m", []) if e is not None)
    return (
        "<h2>Cross-validation</h2><p>Each trial left out in turn: learned on the others, the "
        "FSM replayed open loop along its recorded motion (<code>ima check</code>). Error: "
        "where a boundary fired minus where the operator changed motion, metres along the "
        f"odometry path. Median |error| {_fmt(cv['median_abs_error_m'])} m, largest "
        f"{_fmt(cv['max_abs_error_m'])} m; {cv['missed']} missed (not fired by its guards), "
        f"{cv['early']} early; the route's end {_e(ends or 'never reached')} m.</p>"
        "<table><tr><th>boundary</th><th>trials</th><th class='f'>errors (m)</th></tr>"
        f"{rows}</table>"
    )


def render(data: Json, evaluation: Json | None = None, cross_validation: Json | None = None) -> str:
    """The whole page as one HTML string."""
    title = f"Learned route {data['world']}/{data['route']}"
    guards = "".join(_guard_table(t) for t in data["transitions"])
    trials = ", ".join(_e(t) for t in data.get("trials", []))
    body = (
        f"<h1>{_e(title)}</h1>"
        f"<p>{len(data['states'])} states, {len(data['transitions'])} transitions, learned "
        f"from {len(data.get('trials', []))} trials ({trials}); one sample every "
        f"{data['tau']:.3g} s.</p>"
        f'<h2>The FSM</h2><div class="diagram">{_diagram(data)}</div>'
        f"<h2>Guards</h2><p>Each transition's guards with their levels and weights, and the "
        f"evidence they were chosen on: consistency (CI per window sample), the correlation "
        f"rho with the motor change and its lag.</p>{guards}"
        f"<h2>Salient features at each boundary</h2>{_boundaries(data)}"
        + (_evaluation(evaluation) if evaluation else "")
        + (_cross_validation(cross_validation) if cross_validation else "")
    )
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        f"<title>{_e(title)}</title><style>{CSS}</style></head><body>{body}</body></html>"
    )
