"""The Itti-Koch-Niebur (1998) saliency map: the attention operator the thesis tried and abandoned.

Appendix A of the thesis used this bottom-up operator to look for visual landmarks: if the same
attention foci came back at the same place in every teach trial, they could guard the FSM. They
did not (thesis Fig. 101), and this module exists to measure that again on our camera frames.

The model, as in the paper:

* intensity ``I = (r + g + b) / 3``; ``r, g, b`` divided by ``I`` where ``I`` exceeds a tenth of
  its maximum (zero elsewhere, where hue is meaningless); broadly tuned colour channels
  ``R = r - (g + b)/2``, ``G = g - (r + b)/2``, ``B = b - (r + g)/2``,
  ``Y = (r + g)/2 - |r - g|/2 - b``, negatives set to zero;
* dyadic Gaussian pyramids (``cv2.pyrDown``) of I, R, G, B, Y, and orientation pyramids: the
  energy of a quadrature pair of Gabor filters (``cv2.getGaborKernel``) at 0, 45, 90 and 135
  degrees applied to every level of the intensity pyramid;
* centre-surround differences ``|F(c) - F(s)|`` with the surround interpolated to the centre's
  size; for colour the paper's double-opponent ``|(R - G)(c) - (G - R)(s)|`` and
  ``|(B - Y)(c) - (Y - B)(s)|``;
* the normalisation operator N: scale a map to [0, 1], then multiply it by ``(1 - m)^2`` where
  ``m`` is the mean of its other local maxima (3x3 maxima above a tenth of the range, as in
  Itti's toolkit), so a map with one strong peak is promoted and a map with many similar peaks
  is suppressed;
* conspicuity maps by across-scale addition at the combination level, and
  ``S = (N(I) + N(C) + N(O)) / 3``; foci by winner-take-all with inhibition of return.

Adaptation to small frames: the paper's nine scales (0..8) suit a 640x480 input, whose scale 8 is
a 3x2 map; centres are scales {2, 3, 4}, surrounds ``c + {3, 4}``, combination at scale 4. A
160x120 camera frame is scale 2 of such an input, so the whole scheme is shifted down by the
number of levels the frame lacks: for 160x120 (levels 0..6, level 6 is 3x2) centres are {0, 1,
2}, surrounds {3, 4, 5, 6}, combination at level 2 (40x30). Smaller frames keep only the
(c, s) pairs that still fit; a frame with none raises :class:`ImaError`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import NamedTuple

import cv2
import numpy as np

from ima.errors import ImaError

PAPER_LEVELS = 9
PAPER_CENTRES = (2, 3, 4)
PAPER_DELTAS = (3, 4)
ORIENTATIONS = (0.0, np.pi / 4, np.pi / 2, 3 * np.pi / 4)
MIN_LEVEL_SIDE = 2

_GABOR_SIZE = 9
_GABOR_SIGMA = 2.0
_GABOR_WAVELENGTH = 5.0


class Focus(NamedTuple):
    """One attention focus: frame pixel column ``x``, row ``y`` and the saliency there."""

    x: int
    y: int
    value: float


class Scales(NamedTuple):
    """The pyramid plan for one frame size: depth, (centre, surround) pairs, combination level."""

    levels: int
    pairs: tuple[tuple[int, int], ...]
    combine: int


def scales_for(height: int, width: int) -> Scales:
    """The paper's scale scheme shifted to a frame of ``height`` x ``width`` (see module doc)."""
    levels, h, w = 1, height, width
    while True:
        h, w = (h + 1) // 2, (w + 1) // 2
        if min(h, w) < MIN_LEVEL_SIDE:
            break
        levels += 1
    shift = max(0, PAPER_LEVELS - levels)
    centres = [c - shift for c in PAPER_CENTRES if c - shift >= 0]
    pairs = tuple(
        (c, c + d) for c in centres for d in PAPER_DELTAS if c + d <= min(levels, PAPER_LEVELS) - 1
    )
    if not pairs:
        raise ImaError(
            f"a {width}x{height} frame is too small for centre-surround differences",
            key="frame",
            hint="the smaller side of a frame must be at least 17 pixels (five pyramid levels)",
        )
    return Scales(levels, pairs, max(c for c, _ in pairs))


def _check_frame(frame: object) -> np.ndarray:
    if not isinstance(frame, np.ndarray):
        raise ImaError(f"a frame must be a numpy array, got {type(frame).__name__}", key="frame")
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise ImaError(
            f"a frame must have shape (H, W, 3), got {frame.shape}",
            key="frame",
            hint="pass one RGB image, not a stack or a grey image",
        )
    if frame.dtype != np.uint8:
        raise ImaError(
            f"a frame must be uint8 RGB, got {frame.dtype}",
            key="frame",
            hint="camera frames are uint8; convert with (x * 255).astype(np.uint8)",
        )
    return frame


def _pyramid(image: np.ndarray, levels: int) -> list[np.ndarray]:
    out = [image]
    for _ in range(levels - 1):
        out.append(cv2.pyrDown(out[-1]))
    return out


def _gabor_pair(theta: float) -> tuple[np.ndarray, np.ndarray]:
    """Even (zero-mean) and odd Gabor kernels at ``theta``: their energy ignores edge phase."""
    size = (_GABOR_SIZE, _GABOR_SIZE)
    even = cv2.getGaborKernel(size, _GABOR_SIGMA, theta, _GABOR_WAVELENGTH, 1.0, 0.0)
    odd = cv2.getGaborKernel(size, _GABOR_SIGMA, theta, _GABOR_WAVELENGTH, 1.0, np.pi / 2)
    even -= even.mean()
    return even.astype(np.float32), odd.astype(np.float32)


_GABORS = tuple(_gabor_pair(t) for t in ORIENTATIONS)


def _orientation(level: np.ndarray, kernels: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    even = cv2.filter2D(level, cv2.CV_32F, kernels[0], borderType=cv2.BORDER_REFLECT)
    odd = cv2.filter2D(level, cv2.CV_32F, kernels[1], borderType=cv2.BORDER_REFLECT)
    return cv2.magnitude(even, odd)


def _to_size(image: np.ndarray, like: np.ndarray) -> np.ndarray:
    h, w = like.shape[:2]
    if image.shape[:2] == (h, w):
        return image
    shrinking = image.shape[0] > h
    return cv2.resize(
        image, (w, h), interpolation=cv2.INTER_AREA if shrinking else cv2.INTER_LINEAR
    )


def normalise(feature_map: np.ndarray) -> np.ndarray:
    """Itti's N(.): promote a map with a few strong peaks, suppress one with many alike."""
    m = np.asarray(feature_map, dtype=np.float32)
    lo, hi = float(m.min()), float(m.max())
    if not np.isfinite(hi - lo) or hi - lo <= 1e-12:
        return np.zeros_like(m)
    m = (m - lo) / (hi - lo)
    dilated = cv2.dilate(m, np.ones((3, 3), np.uint8))
    peaks = m[(m >= dilated) & (m >= 0.1)]
    if peaks.size > 1:
        others = np.sort(peaks)[:-1]
        mean_other = float(others.mean())
    else:
        mean_other = 0.0
    return m * (1.0 - mean_other) ** 2


def _channels(frame: np.ndarray) -> dict[str, np.ndarray]:
    rgb = frame.astype(np.float32) / 255.0
    intensity = rgb.mean(axis=2)
    lit = intensity > 0.1 * float(intensity.max())
    safe = np.where(lit, intensity, 1.0)[..., None]
    r, g, b = np.moveaxis(np.where(lit[..., None], rgb / safe, 0.0), 2, 0)
    return {
        "I": intensity,
        "R": np.maximum(r - (g + b) / 2, 0),
        "G": np.maximum(g - (r + b) / 2, 0),
        "B": np.maximum(b - (r + g) / 2, 0),
        "Y": np.maximum((r + g) / 2 - np.abs(r - g) / 2 - b, 0),
    }


def conspicuity_maps(frame_rgb: np.ndarray) -> dict[str, np.ndarray]:
    """The intensity, colour and orientation conspicuity maps at the combination level."""
    frame = _check_frame(frame_rgb)
    plan = scales_for(*frame.shape[:2])
    depth = max(s for _, s in plan.pairs) + 1
    pyr = {k: _pyramid(np.ascontiguousarray(v), depth) for k, v in _channels(frame).items()}
    rg = [pyr["R"][i] - pyr["G"][i] for i in range(depth)]
    by = [pyr["B"][i] - pyr["Y"][i] for i in range(depth)]
    oriented = [[_orientation(level, k) for level in pyr["I"]] for k in _GABORS]
    base = pyr["I"][plan.combine]

    def across(maps: Sequence[list[np.ndarray]], sign: float = 1.0) -> np.ndarray:
        total = np.zeros_like(base)
        for feature, (c, s) in itertools.product(maps, plan.pairs):
            diff = np.abs(feature[c] - sign * _to_size(feature[s], feature[c]))
            total += _to_size(normalise(diff), base)
        return total

    # (R - G)(c) - (G - R)(s) = (R - G)(c) + (R - G)(s): the paper's double-opponent form.
    colour = across([rg], -1.0) + across([by], -1.0)
    orientation = sum((normalise(across([o])) for o in oriented), np.zeros_like(base))
    return {"intensity": across([pyr["I"]]), "colour": colour, "orientation": orientation}


def saliency_map(frame_rgb: np.ndarray) -> np.ndarray:
    """The saliency map S of an RGB uint8 frame, upsampled to the frame's (H, W), non-negative."""
    frame = _check_frame(frame_rgb)
    maps = conspicuity_maps(frame)
    small = (
        normalise(maps["intensity"]) + normalise(maps["colour"]) + normalise(maps["orientation"])
    ) / 3.0
    h, w = frame.shape[:2]
    full = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
    return np.maximum(full, 0.0).astype(np.float64)


def default_ior_radius(height: int, width: int) -> float:
    """Inhibition-of-return disc radius: a sixth of the frame's smaller side, as Itti's FOA."""
    return min(height, width) / 6.0


def foci(saliency: np.ndarray, n: int = 5, ior_radius: float | None = None) -> list[Focus]:
    """Winner-take-all with inhibition of return: up to ``n`` successive maxima of ``saliency``.

    Each winner suppresses a disc of ``ior_radius`` pixels around it before the next is chosen;
    fewer than ``n`` foci come back once nothing salient is left (the map is all zero).
    """
    s = np.asarray(saliency, dtype=np.float64)
    if s.ndim != 2 or s.size == 0:
        raise ImaError(
            f"a saliency map must be a non-empty 2-D array, got shape {s.shape}", key="saliency"
        )
    if not np.all(np.isfinite(s)):
        raise ImaError("the saliency map holds NaN or infinite values", key="saliency")
    if n < 0:
        raise ImaError(f"the number of foci must be >= 0, got {n}", key="n")
    radius = default_ior_radius(*s.shape) if ior_radius is None else float(ior_radius)
    if radius <= 0:
        raise ImaError(f"ior_radius must be positive, got {ior_radius}", key="ior_radius")
    s = s.copy()
    rows, cols = np.ogrid[: s.shape[0], : s.shape[1]]
    out: list[Focus] = []
    for _ in range(n):
        y, x = np.unravel_index(int(np.argmax(s)), s.shape)
        value = float(s[y, x])
        if value <= 0.0:
            break
        out.append(Focus(int(x), int(y), value))
        s[(rows - y) ** 2 + (cols - x) ** 2 <= radius**2] = 0.0
    return out


def attend(frame: np.ndarray, n: int = 5, ior_radius: float | None = None) -> list[Focus]:
    """The first ``n`` attention foci of an RGB uint8 frame, in frame pixel coordinates."""
    return foci(saliency_map(frame), n, ior_radius)


def foci_consistency(foci_per_trial: Sequence[Sequence[Sequence[float]]], radius: float) -> float:
    """Fraction of the first trial's foci that recur, within ``radius`` px, in every other trial.

    This is the thesis's test of Fig. 101 ("no single attention focus appears in all five
    images") made a number: 1.0 when every focus of trial 0 has a partner in all the others,
    0.0 when none has (or trial 0 has no focus at all). Foci are (x, y) or (x, y, value).
    """
    if len(foci_per_trial) < 2:
        raise ImaError(
            f"consistency needs foci from at least 2 trials, got {len(foci_per_trial)}",
            key="foci_per_trial",
        )
    if not radius > 0:
        raise ImaError(f"the matching radius must be positive, got {radius}", key="radius")
    points = []
    for i, trial in enumerate(foci_per_trial):
        xy = np.array([tuple(f)[:2] for f in trial], dtype=np.float64).reshape(-1, 2)
        if not np.all(np.isfinite(xy)):
            raise ImaError(f"trial {i} has a non-finite focus", key="foci_per_trial")
        points.append(xy)
    first = points[0]
    if len(first) == 0:
        return 0.0
    recurs = np.ones(len(first), dtype=bool)
    for other in points[1:]:
        if len(other) == 0:
            return 0.0
        d2 = ((first[:, None, :] - other[None, :, :]) ** 2).sum(axis=2)
        recurs &= d2.min(axis=1) <= radius**2
    return float(recurs.mean())


def draw_foci(
    frame: np.ndarray,
    focus_list: Sequence[Focus],
    radius: float | None = None,
    colour: tuple[int, int, int] = (255, 255, 0),
) -> np.ndarray:
    """A copy of ``frame`` with each focus circled and numbered, for figures like Fig. 101."""
    out = np.ascontiguousarray(_check_frame(frame).copy())
    r = max(2, round(radius if radius is not None else default_ior_radius(*frame.shape[:2]) / 2))
    for k, f in enumerate(focus_list, start=1):
        cv2.circle(out, (int(f[0]), int(f[1])), r, colour, 1, cv2.LINE_AA)
        cv2.putText(
            out,
            str(k),
            (int(f[0]) + r, int(f[1])),
            cv2.FONT_HERSHEY_PLAIN,
            0.8,
            colour,
            1,
            cv2.LINE_AA,
        )
    return out
