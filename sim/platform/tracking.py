"""Robot detection for the training platform: the blue head marker in the gantry camera.

The platform's controller (eq. 11-13) needs three numbers per camera frame: the marker's
pixel errors from the image centre (x_err, y_err) and its area in pixels.  Two trackers
give them:

* :class:`CameraTracker` renders the gantry camera, thresholds the image in HSV, cleans the
  mask with erosion and dilation (an opening against specks, then a closing that fills thin
  gaps such as a highlight or a line across the marker) and takes the mask's centroid and
  pixel count, as the paper's PC did with its CMOS camera;
* :class:`IdealTracker` (the default, for speed) computes the same quantities from the
  marker's position projected through the same pinhole camera, with no rendering.

Sign convention: the gantry camera looks straight down with image right = world +x and image
up = world +y, and the errors are signed so that a positive ``x_err`` means the marker lies
toward +x of the camera (the gantry should move +x), likewise ``y_err`` and +y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from gaitcore.sim.offscreen import make_renderer
from gaitcore.sim.platform.scene import ROPE_GROUP, SceneHandles

__all__ = ["CameraConfig", "HsvThreshold", "Measurement", "IdealTracker", "CameraTracker",
           "TRACKING_MODES", "make_tracker", "rgb_to_hsv", "erode", "dilate", "clean_mask",
           "blob"]

TRACKING_MODES = ("ideal", "camera")


@dataclass(frozen=True)
class CameraConfig:
    """Resolution and frame rate of the gantry camera (its field of view is the model's).

    Parameters
    ----------
    width, height : int
        Image size in pixels (16..1280 and 16..960).
    fps : float
        Frames per second, in (0, 240]; the paper's camera ran at 30.
    """

    width: int = 160
    height: int = 120
    fps: float = 30.0

    def __post_init__(self):
        for name, hi in (("width", 1280), ("height", 960)):
            v = getattr(self, name)
            if not (isinstance(v, int) and 16 <= v <= hi):
                raise ValueError(f"CameraConfig.{name} must be an integer in 16..{hi} pixels, "
                                 f"got {v!r}")
        if not (isinstance(self.fps, (int, float)) and 0 < self.fps <= 240):
            raise ValueError(f"CameraConfig.fps must be in (0, 240], got {self.fps!r}")

    def focal_px(self, fovy: float) -> float:
        """Focal length in pixels for a vertical field of view ``fovy`` (rad)."""
        return 0.5 * self.height / math.tan(0.5 * fovy)


@dataclass(frozen=True)
class HsvThreshold:
    """The band of hue (degrees), saturation and value (0..1) that counts as marker blue."""

    hue_min: float = 200.0
    hue_max: float = 260.0
    sat_min: float = 0.5
    val_min: float = 0.2

    def __post_init__(self):
        if not 0 <= self.hue_min < self.hue_max <= 360:
            raise ValueError(f"HsvThreshold needs 0 <= hue_min < hue_max <= 360 degrees, got "
                             f"{self.hue_min}, {self.hue_max}")
        for name in ("sat_min", "val_min"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"HsvThreshold.{name} must be in [0, 1], got "
                                 f"{getattr(self, name)!r}")


class Measurement(NamedTuple):
    """One camera frame's view of the marker: pixel errors from the centre and area (px)."""

    found: bool
    x_err: float
    y_err: float
    area: float


NOT_FOUND = Measurement(False, 0.0, 0.0, 0.0)


def rgb_to_hsv(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue (degrees, 0..360), saturation and value (0..1) of an RGB uint8 image."""
    c = rgb.astype(np.float32) / 255.0
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    v = c.max(axis=-1)
    span = v - c.min(axis=-1)
    s = np.where(v > 0, span / np.maximum(v, 1e-12), 0.0)
    safe = np.maximum(span, 1e-12)
    h = np.where(v == r, (g - b) / safe % 6.0,
                 np.where(v == g, (b - r) / safe + 2.0, (r - g) / safe + 4.0))
    h = np.where(span > 0, h * 60.0, 0.0)
    return h, s, v


def _shifts(mask: np.ndarray, radius: int, combine) -> np.ndarray:
    """Combine the mask with its shifts over a (2 radius + 1) square, edges padded False."""
    h, w = mask.shape
    padded = np.pad(mask, radius, constant_values=False)
    out = None
    for dy in range(2 * radius + 1):
        for dx in range(2 * radius + 1):
            view = padded[dy:dy + h, dx:dx + w]
            out = view.copy() if out is None else combine(out, view)
    return out


def dilate(mask: np.ndarray, radius: int = 1) -> np.ndarray:
    """Binary dilation with a square structuring element of half-size ``radius``."""
    return _shifts(mask, radius, np.logical_or)


def erode(mask: np.ndarray, radius: int = 1) -> np.ndarray:
    """Binary erosion with a square structuring element of half-size ``radius``."""
    return _shifts(mask, radius, np.logical_and)


def clean_mask(mask: np.ndarray, radius: int = 1) -> np.ndarray:
    """Opening (erode, dilate) to drop specks, then closing (dilate, erode) to fill gaps."""
    opened = dilate(erode(mask, radius), radius)
    return erode(dilate(opened, radius), radius)


def blob(mask: np.ndarray) -> Measurement:
    """Centroid error (image-up positive y) and pixel count of a binary mask."""
    area = int(mask.sum())
    if area == 0:
        return NOT_FOUND
    h, w = mask.shape
    rows, cols = np.nonzero(mask)
    u = cols.mean() + 0.5
    v = rows.mean() + 0.5
    return Measurement(True, float(u - 0.5 * w), float(0.5 * h - v), float(area))


class IdealTracker:
    """Marker errors and area from its projected position: no rendering.

    The marker is a sphere of radius r whose centre lies at depth d below the camera; its
    silhouette has radius f r / sqrt(d^2 - r^2) pixels (exact on the optical axis, within a
    few percent across this camera's view).  A marker whose centre projects outside the
    image, or that is not below the camera, is not found.
    """

    mode = "ideal"

    def __init__(self, model: mujoco.MjModel, camera: CameraConfig = CameraConfig(),
                 handles: SceneHandles | None = None):
        self.camera = camera
        self.handles = handles if handles is not None else SceneHandles(model)
        self.focal = camera.focal_px(self.handles.camera_fovy)

    def marker_area(self, depth: float) -> float:
        """Area (px) of the marker seen straight below at ``depth`` (m)."""
        r = self.handles.marker_radius
        if depth <= r:
            return float(self.camera.width * self.camera.height)
        return math.pi * (self.focal * r) ** 2 / (depth * depth - r * r)

    def measure(self, data: mujoco.MjData) -> Measurement:
        cam = self.handles.camera_pos(data)
        mk = self.handles.marker_pos(data)
        depth = float(cam[2] - mk[2])
        if depth <= self.handles.marker_radius:
            return NOT_FOUND
        x_err = self.focal * float(mk[0] - cam[0]) / depth
        y_err = self.focal * float(mk[1] - cam[1]) / depth
        if abs(x_err) > 0.5 * self.camera.width or abs(y_err) > 0.5 * self.camera.height:
            return NOT_FOUND
        return Measurement(True, x_err, y_err, self.marker_area(depth))

    def close(self) -> None:
        """Nothing to release; present so both trackers are used the same way."""


class CameraTracker(IdealTracker):
    """Marker errors and area from a rendered image of the gantry camera (HSV threshold).

    Call :meth:`close` when done (it frees the offscreen OpenGL context).
    """

    mode = "camera"

    def __init__(self, model: mujoco.MjModel, camera: CameraConfig = CameraConfig(),
                 handles: SceneHandles | None = None, hsv: HsvThreshold = HsvThreshold(),
                 morphology_radius: int = 1):
        super().__init__(model, camera, handles)
        if not (isinstance(morphology_radius, int) and 0 <= morphology_radius <= 5):
            raise ValueError(f"morphology_radius must be an integer in 0..5 pixels, got "
                             f"{morphology_radius!r}")
        self.hsv = hsv
        self.morphology_radius = morphology_radius
        self._renderer = make_renderer(model, camera.height, camera.width)
        self._options = mujoco.MjvOption()
        self._options.tendongroup[ROPE_GROUP] = 0
        self.last_image: np.ndarray | None = None
        self.last_mask: np.ndarray | None = None

    def threshold(self, image: np.ndarray) -> np.ndarray:
        h, s, v = rgb_to_hsv(image)
        t = self.hsv
        return (h >= t.hue_min) & (h <= t.hue_max) & (s >= t.sat_min) & (v >= t.val_min)

    def measure(self, data: mujoco.MjData) -> Measurement:
        self._renderer.update_scene(data, camera=self.handles.camera,
                                    scene_option=self._options)
        image = self._renderer.render()
        mask = self.threshold(image)
        if self.morphology_radius:
            mask = clean_mask(mask, self.morphology_radius)
        self.last_image, self.last_mask = image, mask
        return blob(mask)

    def close(self) -> None:
        self._renderer.close()


def make_tracker(mode: str, model: mujoco.MjModel, camera: CameraConfig = CameraConfig(),
                 handles: SceneHandles | None = None) -> IdealTracker:
    """The tracker for ``mode`` ("ideal" or "camera")."""
    if mode == "ideal":
        return IdealTracker(model, camera, handles)
    if mode == "camera":
        return CameraTracker(model, camera, handles)
    raise ValueError(f"tracking mode must be one of {TRACKING_MODES}, got {mode!r}")
