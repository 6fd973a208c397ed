"""Changed geometry: a world with its corridors lengthened or shortened, for evaluation.

A route taught on one floor and driven on a floor whose corridors are longer or shorter is the
plainest test of whether the learned chain finds its places by what it senses or by how far it
has driven. A :class:`Stretch` is a piecewise-affine map of one axis: coordinates below
``start`` stay, those in ``[start, end]`` are scaled by ``factor`` about ``start``, those
beyond ``end`` move by ``(factor - 1) * (end - start)``. Applied to everything in a world
(walls, openings, windows, posts, boxes' centres, magnetic anomalies, light zones, people's
paths, places, routes, ground areas), it lengthens (``factor > 1``) or shortens every corridor
that runs along the axis across the interval, and leaves its width and everything outside the
interval as it was. A box keeps its size (it is an object in the corridor, not the building);
a door or window inside the interval is scaled with it.

:func:`route_stretches` picks one stretch per leg of a route, along the leg's main axis, over
the leg less :data:`CORNER_MARGIN` at each bend (so corners keep their shape); legs along one
axis whose intervals overlap share one. :func:`stretched_world` writes the changed world as a
world file (it is data like any other), so every runner and every process reads it by path.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ima.config import read_yaml
from ima.errors import ImaError
from sims.world_file import load_world

AXES = ("x", "y")
CORNER_MARGIN = 1.5  # m kept unchanged on each side of a route's bend
MIN_FACTOR, MAX_FACTOR = 0.3, 3.0


@dataclass(frozen=True)
class Stretch:
    """Scale ``axis`` by ``factor`` over ``[start, end]``; what lies beyond ``end`` shifts."""

    axis: str
    start: float
    end: float
    factor: float

    def __post_init__(self) -> None:
        if self.axis not in AXES:
            raise ImaError(f"stretch axis '{self.axis}' is not x or y", key="--stretch")
        if not (math.isfinite(self.start) and math.isfinite(self.end) and self.end > self.start):
            raise ImaError(
                f"stretch interval [{self.start}, {self.end}] is empty or not finite",
                key="--stretch",
                hint="give AXIS:FROM:TO:FACTOR with FROM < TO",
            )
        if not MIN_FACTOR <= self.factor <= MAX_FACTOR:
            raise ImaError(
                f"stretch factor {self.factor} is outside [{MIN_FACTOR}, {MAX_FACTOR}]",
                key="--stretch",
            )

    @property
    def index(self) -> int:
        return AXES.index(self.axis)

    @property
    def shift(self) -> float:
        """How far everything beyond the interval moves (m; negative when shortened)."""
        return (self.factor - 1.0) * (self.end - self.start)

    def coordinate(self, u: np.ndarray | float) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        inside = self.start + self.factor * (u - self.start)
        return np.where(u <= self.start, u, np.where(u >= self.end, u + self.shift, inside))

    def map(self, points: np.ndarray) -> np.ndarray:
        """Points (..., 2) (or poses (..., 3), heading kept) moved by the stretch."""
        p = np.array(points, dtype=float, copy=True)
        p[..., self.index] = self.coordinate(p[..., self.index])
        return p

    def text(self) -> str:
        return f"{self.axis}:{self.start:g}:{self.end:g}:{self.factor:g}"


def parse_stretch(text: str) -> Stretch:
    """``AXIS:FROM:TO:FACTOR`` (e.g. ``x:1.5:8:1.3``) as a :class:`Stretch`."""
    parts = text.split(":")
    if len(parts) != 4:
        raise ImaError(
            f"--stretch {text!r}: expected AXIS:FROM:TO:FACTOR or a bare FACTOR",
            key="--stretch",
            hint="e.g. --stretch 1.3 (every leg of the route) or --stretch x:1.5:8:1.3",
        )
    try:
        start, end, factor = (float(v) for v in parts[1:])
    except ValueError:
        raise ImaError(f"--stretch {text!r}: FROM, TO and FACTOR must be numbers") from None
    return Stretch(parts[0].strip().lower(), start, end, factor)


def map_points(points: np.ndarray, stretches: Sequence[Stretch]) -> np.ndarray:
    """``points`` through every stretch in order."""
    out = np.asarray(points, dtype=float)
    for s in stretches:
        out = s.map(out)
    return out


def route_stretches(
    world: str | Path, route: str, factor: float, margin: float = CORNER_MARGIN
) -> list[Stretch]:
    """One stretch per leg of ``route`` along its main axis (the leg less ``margin`` at each
    bend), overlapping intervals on one axis merged; each given in the coordinates the
    stretches before it leave (apply them in order)."""
    r = load_world(world).route(route, key="--route")
    pts = np.asarray(r.waypoints, dtype=float)
    spans: dict[str, list[tuple[float, float]]] = {a: [] for a in AXES}
    last = len(pts) - 2
    for i, (p, q) in enumerate(itertools.pairwise(pts)):
        k = 0 if abs(q[0] - p[0]) >= abs(q[1] - p[1]) else 1
        lo_end, hi_end = sorted(((p[k], i > 0), (q[k], i < last)))
        lo = lo_end[0] + (margin if lo_end[1] else 0.0)
        hi = hi_end[0] - (margin if hi_end[1] else 0.0)
        if hi - lo > 0.5:
            spans[AXES[k]].append((float(lo), float(hi)))
    out: list[Stretch] = []
    for axis in AXES:
        merged: list[list[float]] = []
        for lo, hi in sorted(spans[axis]):
            if merged and lo <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], hi)
            else:
                merged.append([lo, hi])
        shift = 0.0  # the stretches already applied on this axis moved what lies beyond them
        for lo, hi in merged:
            s = Stretch(axis, lo + shift, hi + shift, factor)
            out.append(s)
            shift += s.shift
    if not out:
        raise ImaError(f"route '{route}' has no leg long enough to stretch", key="--stretch")
    return out


# --- the world document ----------------------------------------------------------------------


def _refine(points: np.ndarray, s: Stretch, closed: bool = False) -> np.ndarray:
    """The polyline with a vertex wherever it crosses the interval's ends (so the map, affine
    between them, keeps it straight between vertices)."""
    pts = np.asarray(points, dtype=float)
    ring = np.vstack([pts, pts[:1]]) if closed else pts
    out = [ring[0]]
    for a, b in itertools.pairwise(ring):
        ua, ub = a[s.index], b[s.index]
        cuts = sorted(
            ((c - ua) / (ub - ua) for c in (s.start, s.end) if min(ua, ub) < c < max(ua, ub)),
        )
        out.extend(a + t * (b - a) for t in cuts)
        out.append(b)
    res = np.array(out)
    return res[:-1] if closed else res


def _arclength(pts: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])


def _wall(entry: dict[str, Any], s: Stretch) -> dict[str, Any]:
    pts = np.asarray(entry["points"], dtype=float)
    fine = _refine(pts, s)
    moved = s.map(fine)
    out = dict(entry)
    out["points"] = _plain(_dedupe(moved))
    if entry.get("openings"):
        before, after = _arclength(fine), _arclength(moved)
        openings = []
        for o in entry["openings"]:
            width = float(o.get("width", 1.0))
            a, b = float(o["at"]) - width / 2, float(o["at"]) + width / 2
            a2, b2 = np.interp([a, b], before, after)
            at, wide = round(float(a2 + b2) / 2, 6), round(float(b2 - a2), 6)
            openings.append({**o, "at": at, "width": wide})
        out["openings"] = openings
    return out


def _dedupe(pts: np.ndarray) -> np.ndarray:
    keep = [0] + [i for i in range(1, len(pts)) if np.linalg.norm(pts[i] - pts[i - 1]) > 1e-9]
    return pts[keep]


def _plain(pts: np.ndarray) -> list[list[float]]:
    return [[round(float(x), 6), round(float(y), 6)] for x, y in np.asarray(pts)[:, :2]]


def _point(p: Any, s: Stretch) -> list[float]:
    return _plain(s.map(np.asarray([p], dtype=float)))[0]


def stretch_document(doc: dict[str, Any], s: Stretch) -> dict[str, Any]:
    """A world file's content (plain data) with one stretch applied to everything in it."""
    out = dict(doc)
    for key in ("walls", "windows"):
        if doc.get(key):
            out[key] = [_wall(w, s) for w in doc[key]]
    for key in ("posts", "boxes", "anomalies"):
        if doc.get(key):
            out[key] = [{**e, "at": _point(e["at"], s)} for e in doc[key]]
    if doc.get("light_zones"):
        zones = []
        for z in doc["light_zones"]:
            x0, y0, x1, y1 = (float(v) for v in z["rect"])
            (a, b), (c, d) = _plain(s.map(np.array([[x0, y0], [x1, y1]])))
            zones.append({**z, "rect": [a, b, c, d]})
        out["light_zones"] = zones
    if doc.get("people"):
        out["people"] = [
            {**p, "path": _plain(_dedupe(s.map(_refine(np.asarray(p["path"], float), s))))}
            for p in doc["people"]
        ]
    if doc.get("places"):
        out["places"] = {n: _point(p, s) for n, p in doc["places"].items()}
    if doc.get("routes"):
        routes = {}
        for name, r in doc["routes"].items():
            wps = [w if isinstance(w, str) else _point(w, s) for w in r["waypoints"]]
            routes[name] = {**r, "waypoints": wps}
        out["routes"] = routes
    if isinstance(doc.get("start"), dict):
        out["start"] = {**doc["start"], "at": _point(doc["start"]["at"], s)}
    ground = doc.get("ground")
    if isinstance(ground, dict) and ground.get("areas"):
        areas = []
        for a in ground["areas"]:
            poly = s.map(_refine(np.asarray(a["polygon"], dtype=float), s, closed=True))
            areas.append({**a, "polygon": _plain(_dedupe(poly))})
        out["ground"] = {**ground, "areas": areas}
    return out


def _source(world: str | Path) -> Path:
    return Path(load_world(world).file)


def stretched_world(
    world: str | Path, stretches: Sequence[Stretch], folder: str | Path | None = None
) -> Path:
    """Write ``world`` (a built-in name or a world file) with ``stretches`` applied, as a world
    file named by its content in ``folder`` (a temporary folder by default); returns its path.
    The file is checked by loading it, so a stretch that pushes a route into a wall fails
    here, naming the route."""
    if not stretches:
        raise ImaError("no stretch given", key="--stretch")
    src = _source(world)
    doc = read_yaml(src, what="world file").value
    if not isinstance(doc, dict):
        raise ImaError("a world file is a mapping", file=src)
    for s in stretches:
        doc = stretch_document(doc, s)
    tag = "+".join(s.text() for s in stretches)
    doc["name"] = f"{doc.get('name', 'world')}-stretched"
    doc["description"] = f"{doc.get('description', '')} (stretched {tag})".strip()
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)
    digest = hashlib.sha1(
        json.dumps([str(src.resolve()), text], sort_keys=True).encode()
    ).hexdigest()[:12]
    out = Path(folder) if folder is not None else Path(tempfile.gettempdir()) / "ima-worlds"
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{src.stem}-stretched-{digest}.yaml"
    if not path.exists():
        tmp = path.with_suffix(".tmp")
        tmp.write_text(f"# {src.name} stretched {tag} (sims.stretch)\n" + text)
        tmp.replace(path)
    load_world(path)
    return path
