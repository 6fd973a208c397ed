"""An RGB camera as its robot describes it (Scooter's: 160 x 120, 85 degrees across), rendered
from the 2D world, one ray per column.

Each column casts one ray (the shared ray caster); the first surface it meets is drawn as a
vertical span whose height falls with depth, coloured by its material and textured by where the
ray struck it (brick courses, window mullions, door frames, brushed steel). Above and below are
ceiling and floor indoors, sky and ground (lawn, sidewalk) outdoors. Light comes last: the
lighting condition's tint and brightness, the ambient factor of the light zone the robot is in,
sunlight glowing through windows and, with glare, a haze and a bloom around bright windows or
the sun. Everything is vectorised numpy; the thesis's hue, brightness and edge counts are
computed from these frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from ima.geometry import to_world, wrap
from ima.robot import Camera as CameraSpec
from sims.lighting import Lighting
from sims.sensors.raycast import Scene
from sims.world import BARK, BRICK, CONCRETE, DOOR, FABRIC, FLAT, GLASS, STEEL, WOOD, World

FAR = 60.0  # m; nothing beyond is drawn
GROUND_RES = 0.2  # m per ground-raster cell
SUN = np.array([255.0, 244.0, 214.0], dtype=np.float32)


@dataclass
class Appearance:
    """Per hit index (segments, then circles): colour (N, 3), texture code (N,), height (N,)."""

    colour: np.ndarray
    texture: np.ndarray
    height: np.ndarray


class Camera:
    def __init__(
        self, world: World, rng: np.random.Generator, lighting: Lighting, spec: CameraSpec
    ) -> None:
        self.rng = rng
        self.spec = spec
        self.width, self.height, self.hfov = spec.width, spec.height, math.radians(spec.hfov_deg)
        self.eye = spec.mount.z if spec.mount.z > 0 else 1.0  # m above the floor
        w, h = self.width, self.height
        self.indoor = world.indoor
        self.f = (w / 2) / math.tan(self.hfov / 2)
        self.horizon = h / 2
        cols = np.arange(w) + 0.5
        self.tan_a = (w / 2 - cols) / self.f  # positive to the left
        self.alpha = np.arctan(self.tan_a)
        self.cos_a = np.cos(self.alpha)
        self.rows = (np.arange(h, dtype=np.float32) + 0.5)[:, None]
        self.floor_rows = np.arange(int(self.horizon), h)
        self.floor_dist = self.f * self.eye / (self.floor_rows + 0.5 - self.horizon)
        self._ground = _ground_raster(world) if world.ground_areas else None
        self.floor_colour = np.array(world.floor_colour, dtype=np.float32)
        self.ceiling_colour = np.array(world.ceiling_colour, dtype=np.float32)
        self.set_lighting(lighting)

    def set_lighting(self, lighting: Lighting) -> None:
        self.lighting = lighting
        self.gain = (np.array(lighting.tint, dtype=np.float32) * lighting.brightness)[:, None, None]
        self.background = self._background()

    def _background(self) -> np.ndarray:
        """Ceiling or sky above the horizon, floor below, channel-first (3, H, W)."""
        r = self.rows[:, 0]
        above = r < self.horizon
        bg = np.empty((self.height, 3), dtype=np.float32)
        if self.indoor:
            bg[above] = self.ceiling_colour * (0.75 + 0.25 * (r[above] / self.horizon))[:, None]
        else:
            sky = np.array(self.lighting.sky, dtype=np.float32)
            lift = (r[above] / self.horizon)[:, None]  # paler towards the horizon
            bg[above] = sky * (1 - 0.35 * lift) + 235.0 * 0.35 * lift
        depth = (r[~above] - self.horizon) / (self.height - self.horizon)
        bg[~above] = self.floor_colour * (0.6 + 0.4 * depth)[:, None]
        return np.ascontiguousarray(np.broadcast_to(bg.T[:, :, None], (3, self.height, self.width)))

    def render(
        self,
        scene: Scene,
        look: Appearance,
        x: float,
        y: float,
        theta: float,
        ambient: float = 1.0,
    ) -> np.ndarray:
        """One (height, width, 3) uint8 RGB frame from the robot's pose."""
        c, s = math.cos(theta), math.sin(theta)
        ox, oy = to_world((x, y, theta), self.spec.mount.xy)
        ang = theta + self.alpha
        dx, dy = np.cos(ang), np.sin(ang)
        dist, index = scene.cast(ox, oy, dx, dy, FAR, reach=math.inf, forward=(c, s), fov=self.hfov)
        hit = index >= 0
        z = np.maximum(dist * self.cos_a, 0.05).astype(np.float32)
        k = np.where(hit, index, 0)
        height = np.where(hit, look.height[k], 0.0).astype(np.float32)
        top = self.horizon - self.f * (height - self.eye) / z
        bottom = np.where(hit, self.horizon + self.f * self.eye / z, -1.0)
        wall = ((self.rows >= top) & (self.rows < bottom)).astype(np.float32)

        if self._ground is not None:
            bg = self.background.copy()
            self._cast_ground(bg, ox, oy, c, s)
        else:
            bg = self.background
        hx, hy = ox + dist * dx, oy + dist * dy
        yw = self.eye + (self.horizon - self.rows) * (z / self.f)  # height on the surface
        shade = np.ones((self.height, self.width), dtype=np.float32)
        glow = None
        normals = None if self.indoor else scene.normals(index, hx, hy)
        u = None
        tex = np.where(hit, look.texture[k], -1)
        for code in np.unique(tex[hit]):
            if u is None and code in _NEEDS_U:
                u = self._along(scene, index, hit, hx, hy)[None, :]
            cols = (tex == code) & (z < 12.0) if code in _FADES else tex == code
            pane = _texture(int(code), shade, cols, yw, u, height[None, :])
            if pane is not None:
                normals = scene.normals(index, hx, hy) if normals is None else normals
                glow = pane * self.lighting.sun_factor(normals)[None, :].astype(np.float32)
        if self.indoor:
            light = 1.0 / (1.0 + 0.035 * z)
        else:
            assert normals is not None
            sx, sy = math.cos(self.lighting.sun_azimuth), math.sin(self.lighting.sun_azimuth)
            light = 0.7 + 0.3 * np.abs(normals[:, 0] * sx + normals[:, 1] * sy)
        shade *= light.astype(np.float32)[None, :]
        rgb = np.ascontiguousarray(look.colour[k].T)[:, None, :] * shade
        img = bg + wall * (rgb - bg)
        jitter = 1.0 + 0.01 * float(self.rng.standard_normal())
        img *= self.gain * np.float32(ambient * jitter)
        if glow is not None:
            glow *= wall
            img += glow * (SUN[:, None, None] - img)
        haze = self._glare(glow, theta)
        if isinstance(haze, float):
            img *= np.float32(1.0 - haze)
            img += np.float32(255.0 * haze)
        elif haze is not None:
            img += haze * (255.0 - img)
        np.clip(img, 0.0, 255.0, out=img)
        u8 = img.astype(np.uint8)
        return cv2.merge([u8[0], u8[1], u8[2]])

    def _along(
        self, scene: Scene, index: np.ndarray, hit: np.ndarray, hx: np.ndarray, hy: np.ndarray
    ) -> np.ndarray:
        """Where along the surface each ray struck (m), for textures."""
        n = scene.n_segments
        u = np.zeros(self.width)
        seg = hit & (index < n)
        i = index[seg]
        u[seg] = np.hypot(hx[seg] - scene.x0[i], hy[seg] - scene.y0[i])
        circ = index >= n
        if np.any(circ):
            cc = scene.circles[index[circ] - n]
            u[circ] = np.arctan2(hy[circ] - cc[:, 1], hx[circ] - cc[:, 0]) * cc[:, 2]
        return u

    def _cast_ground(self, img: np.ndarray, ox: float, oy: float, c: float, s: float) -> None:
        raster, x_min, y_min = self._ground  # type: ignore[misc]
        fwd = self.floor_dist[:, None]
        gx = ox + fwd * (c - self.tan_a[None, :] * s)
        gy = oy + fwd * (s + self.tan_a[None, :] * c)
        ix = np.clip(((gx - x_min) / GROUND_RES).astype(np.int32), 0, raster.shape[2] - 1)
        iy = np.clip(((gy - y_min) / GROUND_RES).astype(np.int32), 0, raster.shape[1] - 1)
        depth = ((self.floor_rows + 0.5 - self.horizon) / (self.height - self.horizon))[:, None]
        shade = (0.7 + 0.3 * depth).astype(np.float32)
        row0 = int(self.floor_rows[0])
        for ch in range(3):
            img[ch, row0:] = raster[ch][iy, ix] * shade

    def _glare(self, glow: np.ndarray | None, theta: float) -> np.ndarray | float | None:
        """A washed-out haze (a float when it is even) and a bloom around windows and sun."""
        g = self.lighting.glare
        if g <= 0.0:
            return None
        sun_col = None
        if not self.indoor:
            rel = wrap(self.lighting.sun_azimuth - theta)
            if abs(rel) < self.hfov / 2 + 0.3:
                sun_col = self.width / 2 - self.f * math.tan(rel)
        if glow is None and sun_col is None:
            return 0.12 * g
        profile = np.full(self.width, 0.12 * g, dtype=np.float32)
        if glow is not None:
            kernel = np.ones(15, dtype=np.float32) / 15
            profile += g * np.convolve(glow.max(axis=0), kernel, mode="same")
        haze = np.broadcast_to(profile[None, :], (self.height, self.width)).copy()
        if sun_col is not None:
            sun_row = self.horizon - self.f * math.tan(self.lighting.sun_elevation)
            cols = np.arange(self.width)[None, :]
            r2 = ((cols - sun_col) / 30.0) ** 2 + ((self.rows - sun_row) / 30.0) ** 2
            haze += 0.8 * g * np.exp(-r2).astype(np.float32)
        return np.minimum(haze, 0.95)


_NEEDS_U = frozenset({BRICK, GLASS, DOOR, WOOD, STEEL, BARK})
_FADES = frozenset({BRICK, CONCRETE})  # fine courses blur out with distance instead of aliasing


def _texture(
    code: int, shade: np.ndarray, cols: np.ndarray, yw: np.ndarray, u: Any, h: np.ndarray
) -> np.ndarray | None:
    """Darken ``shade`` (rows, cols) in place where material ``code`` shows its pattern on the
    columns ``cols``; for windows, return the glowing pane mask."""
    on = cols[None, :]
    if code == FLAT:
        shade[(yw < 0.10) & on] = 0.55  # baseboard
    elif code == BRICK:
        course = np.floor(yw * (1 / 0.075))
        mortar = (_mod(yw, 0.075) < 0.012) | (_mod(u + 0.11 * _mod(course, 2.0), 0.22) < 0.015)
        shade[mortar & on] = 0.7
    elif code == GLASS:
        frame = (u % 1.5 < 0.08) | (yw < 0.9) | (yw > h - 0.15)
        shade[frame & on] = 0.45
        return (~frame & on).astype(np.float32)
    elif code == DOOR:
        shade[(yw > 2.1) & on] = 1.45
        shade[((u % 0.9 < 0.05) | (np.abs(yw - 1.0) < 0.03)) & on] = 0.6
    elif code == WOOD:
        shade[:, cols] = (0.9 + 0.1 * np.sin(u[0, cols] * 60.0))[None, :]
    elif code == STEEL:
        stripe = 0.94 + 0.06 * np.sin(u[0] * 150.0)
        stripe[np.abs(u[0] % 1.1 - 0.55) < 0.02] = 0.5  # the doors' seam
        shade[:, cols] = stripe[cols][None, :]
    elif code == CONCRETE:
        shade[(_mod(yw, 0.6) < 0.02) & on] = 0.8
    elif code == BARK:
        shade[:, cols] = (0.85 + 0.15 * np.sin(u[0, cols] * 40.0))[None, :]
    elif code == FABRIC:
        shade[(yw < 0.85) & on] = 0.45  # trousers
        shade[(yw > 1.5) & on] = 1.6  # head
    return None


def _mod(x: np.ndarray, period: float) -> np.ndarray:
    """``x mod period`` for non-negative periods; numpy's ``%`` on floats is ten times slower."""
    return x - period * np.floor(x * (1.0 / period))


def _ground_raster(world: World) -> tuple[np.ndarray, float, float]:
    """Ground colour on a grid: the world's floor colour, with its areas painted on top."""
    x0, y0, x1, y1 = world.bounds()
    x_min, y_min = x0 - 30.0, y0 - 30.0
    nx = math.ceil((x1 + 30.0 - x_min) / GROUND_RES)
    ny = math.ceil((y1 + 30.0 - y_min) / GROUND_RES)
    raster = np.empty((ny, nx, 3), dtype=np.uint8)
    raster[:] = world.floor_colour
    for area in world.ground_areas:
        pts = np.round((area.polygon - [x_min, y_min]) / GROUND_RES).astype(np.int32)
        cv2.fillPoly(raster, [pts], tuple(int(v) for v in area.colour))
    return np.ascontiguousarray(raster.transpose(2, 0, 1)).astype(np.float32), x_min, y_min
