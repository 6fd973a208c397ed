"""Angles are wrapped and points rotated into the robot's frame in one place, ``ima.geometry``.

The behaviours and the simulator call ``wrap``/``angle_diff``/``wrap_degrees`` and
``to_body``/``to_world``; a wrap or a point rotation written inline again is found here by its
shape. (The sensors' ray bundles, rotated as direction vectors in the simulator's hot loops, are
not points in a frame and are left out.)
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("behaviors", "sims")
INLINE = {
    "an angle wrapped by hand": re.compile(
        r"math\.remainder\(|%\s*\(?\s*(2(\.0)?\s*\*\s*(math|np)\.pi|math\.tau|np\.tau|TAU|360(\.0)?)"
        r"|(math|np)\.pi\)\s*%"
    ),
    "a point rotated by hand": re.compile(
        r"\bc \* dx \+ s\w* \* dy|\[\[c, s\], \[-s, c\]\]|\[\[c, -s\], \[s, c\]\]"
    ),
}


def inline_geometry(text: str) -> list[str]:
    found = []
    for n, line in enumerate(text.splitlines(), 1):
        code = line.split("#", 1)[0]
        found += [f"{n}: {what}" for what, pat in INLINE.items() if pat.search(code)]
    return found


def test_behaviours_and_the_simulator_use_the_one_geometry() -> None:
    found = {
        str(path.relative_to(ROOT)): hits
        for package in PACKAGES
        for path in sorted((ROOT / package).rglob("*.py"))
        if (hits := inline_geometry(path.read_text()))
    }
    assert found == {}


def test_the_check_finds_the_old_forms() -> None:
    old = [
        "turned += math.remainder(heading - state.heading, 2.0 * math.pi)",
        "return (90.0 - math.degrees(theta)) % 360.0",
        "a = (a + math.pi) % (2.0 * math.pi) - math.pi",
        "lx, ly = c * dx + sn * dy, -sn * dx + c * dy",
        "return points @ np.array([[c, s], [-s, c]]) + (x, y)",
    ]
    assert [len(inline_geometry(line)) for line in old] == [1, 1, 1, 1, 1]
    assert inline_geometry("k = step % 3  # every third") == []
