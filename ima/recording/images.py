"""Camera frames as they are recorded: RGB arrays in the code, standard JPEG in the file.

OpenCV speaks BGR; the conversion happens here, once, so a recorded JPEG opens with the right
colours in any viewer and decodes back to the RGB the rest of the code uses.
"""

from __future__ import annotations

import cv2
import numpy as np

from ima.errors import ImaError
from ima.messages import CompressedImage, Header, Image


def encode_jpeg(
    rgb: np.ndarray, header: Header | None = None, quality: int = 90
) -> CompressedImage:
    """A ``CompressedImage`` holding ``rgb`` (H, W, 3) ``uint8`` as JPEG."""
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ImaError(f"a camera frame is (H, W, 3) uint8 RGB, got {rgb.shape} {rgb.dtype}")
    ok, buf = cv2.imencode(
        ".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(quality)]
    )
    if not ok:
        raise ImaError("JPEG encoding of a camera frame failed")
    return CompressedImage(header=header or Header(), format="jpeg", data=buf.reshape(-1))


def decode_image(msg: CompressedImage) -> np.ndarray:
    """The (H, W, 3) ``uint8`` RGB frame of a ``CompressedImage`` (JPEG or PNG)."""
    bgr = cv2.imdecode(np.asarray(msg.data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ImaError(f"camera frame at t={msg.header.stamp:.3f} s ({msg.format}) does not decode")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def image_rgb(msg: CompressedImage | Image) -> np.ndarray:
    """The (H, W, 3) ``uint8`` RGB frame of a compressed or a raw image (rgb8, bgr8, rgba8,
    bgra8, mono8)."""
    if isinstance(msg, CompressedImage):
        return decode_image(msg)
    data = np.asarray(msg.data, dtype=np.uint8)
    enc = msg.encoding
    if data.ndim == 2:
        data = data[:, :, None]
    if data.ndim != 3 or data.shape[2] not in (1, 3, 4):
        raise ImaError(f"raw camera frame at t={msg.header.stamp:.3f} s has shape {data.shape}")
    if enc in ("mono8", "8UC1") or data.shape[2] == 1:
        return np.repeat(data[:, :, :1], 3, axis=2)
    if enc in ("bgr8", "bgra8"):
        return np.ascontiguousarray(data[:, :, 2::-1])
    if enc in ("rgb8", "rgba8", "8UC3"):
        return np.ascontiguousarray(data[:, :, :3])
    raise ImaError(
        f"raw camera frame encoding '{enc}' is not read",
        hint="record rgb8, bgr8, rgba8, bgra8 or mono8 frames, or compressed ones",
    )
