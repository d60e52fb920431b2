"""The platform camera's heading reading, and the heading bins of the extended state (issue 19).

Which sensor.  The robot's heading, for a state that sees it, could come from the torso
IMU (:mod:`gaitcore.sim.imu`) or from the platform's overhead camera (docs/platform.md).

* The gyro's yaw rate integrates to a heading relative to where the robot was set down, and
  integrates its bias: the IMU of this project (a bias up to 0.01 rad/s after a bench
  calibration) drifts up to 0.57 deg/s, 17 degrees over a 30 s walk and 34 over the 60 s
  an episode may last: more than the +-8 degree bins it would place the robot in.  A bias
  estimated anew at every set-down shrinks that, but the heading stays relative: in the
  paper's own cycle the platform sets the robot down with its heading scattered by up to
  25 degrees (docs/platform.md, ``reset_mode="platform"``), which a gyro cannot see.
* The gantry camera looks straight down at the robot's head marker and already gives the
  platform the robot's position every frame.  With a second, differently coloured dot on
  the head ahead of the round marker (a small change to the marker, none to the platform),
  the line between the two centroids is the heading in the field's own frame: absolute, no
  drift, noisy.  The platform composes the state anyway (the cell comes from its infrared
  sensors), so the heading reaches the controller in the same ``obs`` word, by no new link.

The platform would have the camera: this module models it.  The noise: the camera's focal
length is 60 px / tan(30 deg) = 103.9 px (120 rows, 60 degrees vertically); at the follow
depth of 0.25-0.30 m a pixel is 2.4-2.9 mm, so a dot 4 cm ahead of the marker is 14-17 px
away.  A centroid is good to about 0.3 px (the camera tracker against the projection: at
most 0.27 px over a walk), so the angle of the line between two is good to about
sqrt(2) * 0.3 / 14 rad = 1.7 degrees; :data:`DEFAULT_NOISE_DEG` rounds that up to 2 degrees
(one standard deviation, Gaussian, drawn afresh at every reading).  The reading is the
torso's true yaw plus that noise, wrapped to [-180, 180) degrees; the head is rigid on the
torso.  The camera takes 30 frames/s and the control tick is 100 Hz: a reading per tick is
drawn independently, which only matters where the learner looks, at its decisions, a
stride (over a second) apart.

The bins: ``edges`` (degrees, strictly increasing, inside (-180, 180)) split the heading
into ``len(edges) + 1`` bins, bin ``b`` the number of edges at or below the heading (a
heading on an edge belongs to the bin above it, as a position on a cell line belongs to
the cell above it, docs/platform.md).  The state is ``cell + n_cells * b``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.checks import check_range

__all__ = ["HeadingCamera", "DEFAULT_EDGES_DEG", "DEFAULT_NOISE_DEG", "MAX_NOISE_DEG",
           "check_edges"]

#: The heading bins of issue 19's trial: within 8 degrees of the walking direction, or
#: turned left or right of it.
DEFAULT_EDGES_DEG = (-8.0, 8.0)
#: One standard deviation of the camera's heading, degrees (the module docstring).
DEFAULT_NOISE_DEG = 2.0
#: The largest noise a run may ask for, degrees.
MAX_NOISE_DEG = 30


def check_edges(edges, option: str = "edges") -> tuple[float, ...]:
    """``edges`` as a tuple of floats: at least one, strictly increasing, each inside
    (-180, 180) degrees; else an error naming ``option`` and what it must be."""
    what = (f"{option} must be one or more heading bin edges in degrees, strictly "
            f"increasing, each in (-180, 180)")
    try:
        vals = [float(v) for v in edges]
    except (TypeError, ValueError):
        raise ValueError(f"{what}, got {edges!r}") from None
    if (not vals or any(isinstance(v, bool) for v in edges)
            or not all(math.isfinite(v) and -180 < v < 180 for v in vals)
            or any(b <= a for a, b in zip(vals, vals[1:]))):
        raise ValueError(f"{what}, got {edges!r}")
    return tuple(vals)


@dataclass(frozen=True)
class HeadingCamera:
    """The overhead camera's heading of the robot, binned.

    Parameters
    ----------
    edges_deg : tuple of float
        Bin edges in degrees (:func:`check_edges`).
    noise_deg : float
        Standard deviation of a reading, degrees, in [0, :data:`MAX_NOISE_DEG`].
    """

    edges_deg: tuple = DEFAULT_EDGES_DEG
    noise_deg: float = DEFAULT_NOISE_DEG

    def __post_init__(self):
        object.__setattr__(self, "edges_deg", check_edges(self.edges_deg, "edges_deg"))
        check_range("noise_deg", self.noise_deg, 0.0, MAX_NOISE_DEG, unit="degrees")

    @property
    def n_bins(self) -> int:
        return len(self.edges_deg) + 1

    def read(self, yaw_rad: float, rng: np.random.Generator) -> float:
        """A reading of the true heading ``yaw_rad``: degrees in [-180, 180), with noise
        drawn from ``rng``."""
        deg = math.degrees(yaw_rad) + self.noise_deg * float(rng.standard_normal())
        return (deg + 180.0) % 360.0 - 180.0

    def bin_of(self, deg: float) -> int:
        """The bin of a heading in degrees: the number of edges at or below it."""
        return int(np.searchsorted(self.edges_deg, deg, side="right"))
