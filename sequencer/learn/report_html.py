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

from sequencer.learn.report_belief import belief_chart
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
.legend svg{vertical-align:middle}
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


# --- the evaluation's map: one drawing function per mark, shared by the map and its legend ---

MAP_PX = 700.0  # px of the map's longer side
MARGIN = (56.0, 16.0, 16.0, 40.0)  # px left, top, right, bottom: room for the axes' labels
OK, MISS, CHANGE, CHANGE_EDGE = "#1f6fb4", "#c0392b", "#f5b041", "#7d5a00"
TARGET, START, WALL, POST = "#2e8b57", "#111", "#333", "#8a8f98"


def _trial_line(points: str, colour: str) -> str:
    return (f'<polyline points="{points}" fill="none" stroke="{colour}" stroke-width="1.3" '
            'opacity="0.8"')  # fmt: skip


def _change_mark(cx: float, cy: float) -> str:
    return f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="4" fill="{CHANGE}" stroke="{CHANGE_EDGE}"'


def _start_mark(cx: float, cy: float, heading: float) -> str:
    """A triangle pointing along the start heading (the map's y runs up, the page's down)."""
    c, s = math.cos(heading), math.sin(heading)
    pts = [(9.0, 0.0), (-5.0, 5.0), (-5.0, -5.0)]
    xy = " ".join(f"{cx + c * x - s * y:.1f},{cy - (s * x + c * y):.1f}" for x, y in pts)
    return f'<polygon points="{xy}" fill="{START}" stroke="#fff" stroke-width="0.8"'


def _exemplar_line(points: str) -> str:
    return (f'<polyline points="{points}" fill="none" stroke="#000" stroke-width="2.5" '
            'stroke-dasharray="8 5"')  # fmt: skip


def _target_mark(cx: float, cy: float, r: float) -> str:
    return f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="{r:.1f}" fill="none" stroke="{TARGET}" ' + (
        'stroke-width="2"'
    )


def _post_mark(cx: float, cy: float, r: float) -> str:
    return f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="{max(r, 1.5):.1f}" fill="{POST}" stroke="#555"'


def _nice_step(span: float, ticks: int = 6) -> float:
    """A 1, 2 or 5 times a power of ten step giving about ``ticks`` ticks over ``span``."""
    raw = max(span, 1e-9) / ticks
    power = 10.0 ** math.floor(math.log10(raw))
    return next(m * power for m in (1.0, 2.0, 5.0, 10.0) if m * power >= raw)


class _MapFrame:
    """Metres to the map's pixels: the route's surroundings (3 m round everything drawn)."""

    def __init__(self, pts: np.ndarray) -> None:
        self.lo, self.hi = pts.min(axis=0) - 3.0, pts.max(axis=0) + 3.0
        self.scale = MAP_PX / max(float(np.max(self.hi - self.lo)), 1.0)
        self.w, self.h = (self.hi - self.lo) * self.scale
        self.left, self.top, self.right, self.bottom = MARGIN

    @property
    def size(self) -> tuple[float, float]:
        return self.left + self.w + self.right, self.top + self.h + self.bottom

    def px(self, x: float, y: float) -> tuple[float, float]:
        return (self.left + (x - self.lo[0]) * self.scale,
                self.top + (self.hi[1] - y) * self.scale)  # fmt: skip

    def points(self, path: np.ndarray) -> str:
        return " ".join("{:.1f},{:.1f}".format(*self.px(x, y)) for x, y in path[:, :2])

    def axes(self) -> str:
        """The frame, ticks every nice step in metres, their labels and the axes' names."""
        out = [f'<g class="axes" font-size="11" fill="#333"><rect x="{self.left}" '
               f'y="{self.top}" width="{self.w:.1f}" height="{self.h:.1f}" fill="none" '
               'stroke="#99a"/>']  # fmt: skip
        bottom = self.top + self.h
        for axis in (0, 1):  # a step each: a long corridor still gets ticks across it
            step = _nice_step(float(self.hi[axis] - self.lo[axis]))
            v = math.ceil(self.lo[axis] / step) * step
            while v <= self.hi[axis] + 1e-9:
                label = f"{v:g}"
                if axis == 0:
                    x, _ = self.px(v, self.lo[1])
                    out.append(f'<line class="tick x" x1="{x:.1f}" y1="{bottom:.1f}" '
                               f'x2="{x:.1f}" y2="{bottom + 5:.1f}" stroke="#333"/>'
                               f'<text class="tick-label x" x="{x:.1f}" y="{bottom + 17:.1f}" '
                               f'text-anchor="middle">{label}</text>')  # fmt: skip
                else:
                    _, y = self.px(self.lo[0], v)
                    out.append(f'<line class="tick y" x1="{self.left - 5:.1f}" y1="{y:.1f}" '
                               f'x2="{self.left:.1f}" y2="{y:.1f}" stroke="#333"/>'
                               f'<text class="tick-label y" x="{self.left - 8:.1f}" '
                               f'y="{y + 4:.1f}" '
                               f'text-anchor="end">{label}</text>')  # fmt: skip
                v += step
        cx, cy = self.left + self.w / 2, self.top + self.h / 2
        out.append(f'<text class="label" x="{cx:.1f}" y="{bottom + 34:.1f}" '
                   'text-anchor="middle">x (m)</text>'
                   f'<text class="label" transform="translate(14 {cy:.1f}) rotate(-90)" '
                   'text-anchor="middle">y (m)</text></g>')  # fmt: skip
        return "".join(out)

    def scale_bar(self) -> str:
        """A bar of a round number of metres, about a fifth of the map, in its lower left."""
        metres = _nice_step(float(self.hi[0] - self.lo[0]), ticks=5)
        length = metres * self.scale
        x0, y0 = self.left + 12, self.top + self.h - 14
        return (f'<g class="scale-bar" data-metres="{metres:g}"><rect x="{x0 - 4:.1f}" '
                f'y="{y0 - 16:.1f}" width="{length + 8:.1f}" height="24" fill="#fff" '
                f'opacity="0.8"/><line x1="{x0:.1f}" y1="{y0:.1f}" x2="{x0 + length:.1f}" '
                f'y2="{y0:.1f}" stroke="#000" stroke-width="3"/><text x="{x0 + length / 2:.1f}" '
                f'y="{y0 - 5:.1f}" text-anchor="middle" font-size="11">{metres:g} m</text>'
                "</g>")  # fmt: skip


def _first_pose(traj: np.ndarray) -> list[float] | None:
    """Where a path starts, headed to its first point a decimetre on (data written before
    trials carried their start)."""
    if not len(traj):
        return None
    ahead = traj[np.hypot(*(traj - traj[0]).T) > 0.1]
    dx, dy = (ahead[0] - traj[0]) if len(ahead) else (1.0, 0.0)
    return [float(traj[0][0]), float(traj[0][1]), math.atan2(dy, dx)]


def _map(evaluation: Json) -> str:
    walls = np.asarray(evaluation.get("walls", []), dtype=float).reshape(-1, 4)
    posts = np.asarray(evaluation.get("posts", []), dtype=float).reshape(-1, 3)
    paths = [np.asarray(t["trajectory"], dtype=float).reshape(-1, 2)
             for p in evaluation["policies"] for t in p["trials"]]  # fmt: skip
    exemplar = np.asarray(evaluation.get("exemplar_path", []), dtype=float).reshape(-1, 2)
    target = np.asarray([evaluation["target"]], dtype=float)
    pts = [exemplar, target, *paths]  # the route's surroundings; walls beyond are cut off
    frame = _MapFrame(np.vstack([p for p in pts if len(p)]))
    w, h = frame.size
    clip = (f'<clipPath id="map-area"><rect x="{frame.left}" y="{frame.top}" '
            f'width="{frame.w:.1f}" height="{frame.h:.1f}"/></clipPath>')  # fmt: skip
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0f}" height="{h:.0f}" '
        f'viewBox="0 0 {w:.0f} {h:.0f}" role="img" aria-label="the trials on the map">'
        f"<defs>{clip}</defs>",
        frame.axes(),
        '<g clip-path="url(#map-area)">',
    ]
    for x0, y0, x1, y1 in walls:
        (ax, ay), (bx, by) = frame.px(x0, y0), frame.px(x1, y1)
        parts.append(f'<line class="wall" x1="{ax:.1f}" y1="{ay:.1f}" x2="{bx:.1f}" '
                     f'y2="{by:.1f}" stroke="{WALL}" stroke-width="2"/>')  # fmt: skip
    for x, y, r in posts:
        cx, cy = frame.px(x, y)
        parts.append(f'{_post_mark(cx, cy, r * frame.scale)} class="obstacle"/>')
    if len(exemplar) > 1:
        parts.append(f'{_exemplar_line(frame.points(exemplar))} class="exemplar"/>')
    tx, ty = frame.px(*evaluation["target"])
    radius = float(evaluation.get("radius", 1.5)) * frame.scale
    parts.append(f'{_target_mark(tx, ty, radius)} class="target"/>')
    for p in evaluation["policies"]:
        for t in p["trials"]:
            traj = np.asarray(t["trajectory"], dtype=float).reshape(-1, 2)
            colour = OK if t["success"] else MISS
            if len(traj) > 1:
                parts.append(
                    f'{_trial_line(frame.points(traj), colour)} class="trial" '
                    f'data-policy="{_e(p["policy"])}" '
                    f'data-success="{str(bool(t["success"])).lower()}">'
                    f"<title>{_e(p['policy'])} trial {t['index']}: {_e(t['ending'])}, "
                    f"{_fmt(t['final_error'])} m from the target</title></polyline>"
                )
            start = t.get("start") or _first_pose(traj)
            if start is not None:
                sx, sy = frame.px(start[0], start[1])
                parts.append(f'{_start_mark(sx, sy, float(start[2]))} class="start">'
                             f"<title>trial {t['index']} starts at ({start[0]:.2f}, "
                             f"{start[1]:.2f})</title></polygon>")  # fmt: skip
            for ch in t.get("changes", []):
                if ch.get("x") is None:
                    continue
                cx, cy = frame.px(ch["x"], ch["y"])
                parts.append(
                    f'{_change_mark(cx, cy)} class="change"><title>trial {t["index"]} '
                    f"t={_fmt(ch['time'])} s: {_e(ch['previous'])} &rarr; {_e(ch['state'])} "
                    f"({_e(ch['trigger'])})</title></circle>"
                )
    parts += ["</g>", frame.scale_bar(), "</svg>"]
    return "".join(parts)


def _legend() -> str:
    """The map's marks, each drawn by the function that draws it on the map, and named."""
    entries = [
        ("success", f"{_trial_line('2,9 30,9', OK)}/>"),
        ("failure", f"{_trial_line('2,9 30,9', MISS)}/>"),
        ("start (pointing along the start heading)", f"{_start_mark(16, 9, 0.0)}/>"),
        ("a state change", f"{_change_mark(16, 9)}/>"),
        ("mean demonstration", f"{_exemplar_line('2,9 30,9')}/>"),
        ("target (success radius)", f"{_target_mark(16, 9, 7)}/>"),
        ("obstacle", f"{_post_mark(16, 9, 5)}/>"),
        ("wall", f'<line x1="2" y1="9" x2="30" y2="9" stroke="{WALL}" stroke-width="2"/>'),
    ]
    return (
        '<p class="legend">'
        + "".join(
            f'<span class="entry" data-entry="{_e(name)}"><svg xmlns="http://www.w3.org/2000/svg" '
            f'width="32" height="18">{mark}</svg> {_e(name)}</span>'
            for name, mark in entries
        )
        + "</p>"
    )


def _boundaries_fired(t: Json) -> str:
    """How each boundary of a trial was crossed: B1 guards, B2 distance, ..."""
    fired = []
    for c in t.get("changes", []):
        trigger = str(c.get("trigger", ""))
        if trigger in ("", "start"):
            continue
        where = f"B{c['boundary']}" if c.get("boundary") is not None else _e(c["state"])
        fired.append(f'<span class="fired" data-trigger="{_e(trigger)}">{where} '
                     f"{_e(trigger)}</span>")  # fmt: skip
    return ", ".join(fired) or "-"


def _evaluation(evaluation: Json) -> str:
    rows = []
    for p in evaluation["policies"]:
        for t in p["trials"]:
            changes = " &rarr; ".join(_e(c["state"]) for c in t.get("changes", []))
            ok = '<span class="ok">yes</span>' if t["success"] else '<span class="miss">no</span>'
            dev = (f"{_fmt(t.get('deviation_mean'))} &plusmn; {_fmt(t.get('deviation_std'))}"
                   if t.get("deviation_mean") is not None else "-")  # fmt: skip
            rows.append(
                f'<tr class="trial-row"><td>{_e(p["policy"])}</td><td>{t["index"]}</td>'
                f"<td>{ok}</td><td>{_fmt(t['final_error'])}</td><td>{dev}</td>"
                f"<td>{_fmt(t.get('collisions'))}</td><td>{_fmt(t.get('time'))}</td>"
                f"<td>{_e(t['ending'])}</td>"
                f'<td class="f">{_boundaries_fired(t)}</td><td class="f">{changes}</td></tr>'
            )
    summary = ", ".join(
        f"{_e(p['policy'])} {sum(t['success'] for t in p['trials'])}/{len(p['trials'])}"
        for p in evaluation["policies"]
    )
    charts = "".join(
        belief_chart(t["belief"], f"{p['policy']} trial {t['index']}")
        for p in evaluation["policies"]
        for t in p["trials"]
        if t.get("belief")
    )
    if charts:
        charts = (
            "<h3>The filter sequencer's belief</h3><p>Each state's probability over the "
            f'trial, and the end\'s (<code>done</code>).</p><div class="beliefs">{charts}</div>'
        )
    return (
        f"<h2>Evaluation on {_e(evaluation['world'])}/{_e(evaluation['route'])}</h2>"
        f"<p>{summary} within {_fmt(evaluation.get('radius', 1.5))} m of the target.</p>"
        + _legend()
        + f'<div class="map">{_map(evaluation)}</div>'
        '<table class="trials"><tr><th>policy</th><th>trial</th><th>success</th>'
        "<th>final error (m)</th><th>deviation (m, mean &plusmn; sd)</th><th>collisions</th>"
        '<th>time (s)</th><th>ended</th><th class="f">boundaries crossed by</th>'
        '<th class="f">states</th></tr>' + "".join(rows) + "</table>" + charts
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
