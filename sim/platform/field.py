"""The training field of paper 000 (section 5.1, Fig. 5 and 17): cells, states, regions, sensors.

The field is a 238 x 119 cm floor divided into 17 cm cells, 14 x 7 of them.  The outer ring
of cells is the boundary; the inner 12 x 5 cells are the learner's 60 states, numbered as in
the paper (eq. 20)::

    s = 12 * dy + dx + 1        dx = 0..11 (along x), dy = 0..4 (along y)

so the start cell at (25.5, 59.5) cm, facing +x, is state 25.  The target region is the part
of the boundary past the target line x = 221 cm with 34 <= y < 85 cm (our reading of Fig. 17:
the three boundary cells centred on the start row); every other boundary cell, and anything
off the field, is the danger region.

World frame: the field's corner is the origin, +x along its length (the walking direction),
+y across it, +z up.  SI units throughout (metres, radians).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

__all__ = [
    "FIELD_LENGTH", "FIELD_WIDTH", "CELL", "N_CELLS_X", "N_CELLS_Y", "N_STATES_X",
    "N_STATES_Y", "N_STATES", "START_X", "START_Y", "START_YAW", "START_STATE",
    "TARGET_LINE_X", "TARGET_Y_MIN", "TARGET_Y_MAX", "Region", "FieldConfig", "DEFAULT_FIELD",
    "RangeSensorConfig", "RangeSensors",
]

FIELD_LENGTH = 2.38
FIELD_WIDTH = 1.19
CELL = 0.17
N_CELLS_X = 14
N_CELLS_Y = 7
N_STATES_X = N_CELLS_X - 2
N_STATES_Y = N_CELLS_Y - 2
N_STATES = N_STATES_X * N_STATES_Y
START_X = 0.255
START_Y = 0.595
START_YAW = 0.0
START_STATE = 25
TARGET_LINE_X = 2.21
TARGET_Y_MIN = 0.34
TARGET_Y_MAX = 0.85

# Cell lines are multiples of 0.17 m, which floats do not hit exactly (2.21 / 0.17 =
# 12.999...); a point on a line belongs to the cell above it, within this tolerance.
_LINE_TOL = 1e-9


class Region(IntEnum):
    """What a position on the field means to the learner (reward eq. 21)."""

    NORMAL = 0
    TARGET = 1
    DANGER = 2


def _finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class FieldConfig:
    """Geometry of a training field.

    Parameters
    ----------
    length, width : float
        Floor size along x and y (m); each a whole number (>= 3) of cells.
    cell : float
        Cell size (m), > 0.
    start : tuple of float
        Start position (x, y) of the robot (m); it must lie in an inner (state) cell.
    start_yaw : float
        Heading at the start (rad, 0 = facing +x).
    target_line_x : float
        The target line (m): past it, inside ``target_y``, is the target region.  It must lie
        beyond the start and within the field.
    target_y : tuple of float
        The target band ``[lo, hi)`` across the field (m), inside the field.
    """

    length: float = FIELD_LENGTH
    width: float = FIELD_WIDTH
    cell: float = CELL
    start: tuple[float, float] = (START_X, START_Y)
    start_yaw: float = START_YAW
    target_line_x: float = TARGET_LINE_X
    target_y: tuple[float, float] = (TARGET_Y_MIN, TARGET_Y_MAX)

    def __post_init__(self):
        cell = _finite("FieldConfig.cell", self.cell)
        if cell <= 0:
            raise ValueError(f"FieldConfig.cell must be > 0 m, got {self.cell!r}")
        for name in ("length", "width"):
            v = _finite(f"FieldConfig.{name}", getattr(self, name))
            n = round(v / cell)
            if n < 3 or abs(n * cell - v) > 1e-6:
                raise ValueError(
                    f"FieldConfig.{name} must be a whole number (>= 3) of {cell} m cells, "
                    f"got {v} m ({v / cell:.4g} cells)")
        if len(self.start) != 2:
            raise ValueError(f"FieldConfig.start must be (x, y) in m, got {self.start!r}")
        sx = _finite("FieldConfig.start[0]", self.start[0])
        sy = _finite("FieldConfig.start[1]", self.start[1])
        _finite("FieldConfig.start_yaw", self.start_yaw)
        ix, iy = self.cell_of(sx, sy)
        if not (1 <= ix <= self.n_cells_x - 2 and 1 <= iy <= self.n_cells_y - 2):
            raise ValueError(
                f"FieldConfig.start {self.start!r} is not in a state cell: the field "
                f"{self.length} x {self.width} m has state cells for "
                f"{cell} <= x < {self.length - cell:.3f} m and "
                f"{cell} <= y < {self.width - cell:.3f} m")
        tx = _finite("FieldConfig.target_line_x", self.target_line_x)
        if not (sx < tx <= self.length):
            raise ValueError(f"FieldConfig.target_line_x must be in ({sx}, {self.length}] m "
                             f"(past the start, on the field), got {tx}")
        if len(self.target_y) != 2:
            raise ValueError(f"FieldConfig.target_y must be (lo, hi) in m, got "
                             f"{self.target_y!r}")
        lo = _finite("FieldConfig.target_y[0]", self.target_y[0])
        hi = _finite("FieldConfig.target_y[1]", self.target_y[1])
        if not (0.0 <= lo < hi <= self.width):
            raise ValueError(f"FieldConfig.target_y must satisfy 0 <= lo < hi <= "
                             f"{self.width} m, got {self.target_y!r}")

    @property
    def n_cells_x(self) -> int:
        return round(self.length / self.cell)

    @property
    def n_cells_y(self) -> int:
        return round(self.width / self.cell)

    @property
    def n_states_x(self) -> int:
        return self.n_cells_x - 2

    @property
    def n_states_y(self) -> int:
        return self.n_cells_y - 2

    @property
    def n_states(self) -> int:
        """Number of learner states (inner cells), 60 for the paper's field."""
        return self.n_states_x * self.n_states_y

    @property
    def start_state(self) -> int:
        return self.state(*self.start)

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """Cell indices (ix, iy) of a position, 0 at the field corner (may lie off the field)."""
        return (math.floor(x / self.cell + _LINE_TOL), math.floor(y / self.cell + _LINE_TOL))

    def grid_of(self, x: float, y: float) -> tuple[int, int]:
        """The paper's (dx, dy) of a position: cell indices counted from the first inner cell."""
        ix, iy = self.cell_of(x, y)
        return ix - 1, iy - 1

    def region(self, x: float, y: float) -> Region:
        """Normal (a state cell), target (past the line, in the band) or danger (the rest)."""
        if x >= self.target_line_x and self.target_y[0] <= y < self.target_y[1]:
            return Region.TARGET
        dx, dy = self.grid_of(x, y)
        if 0 <= dx < self.n_states_x and 0 <= dy < self.n_states_y:
            return Region.NORMAL
        return Region.DANGER

    def state(self, x: float, y: float) -> int | None:
        """State s = n_states_x * dy + dx + 1 (1..60) of a position in a state cell, else None."""
        dx, dy = self.grid_of(x, y)
        if 0 <= dx < self.n_states_x and 0 <= dy < self.n_states_y:
            return self.n_states_x * dy + dx + 1
        return None

    def nearest_state(self, x: float, y: float) -> int:
        """The state of the inner cell nearest to a position (the position's own if inner).

        A Discrete observation must always be a state, also on the step that ends an episode
        in the boundary ring: this is the state cell the robot left it from.
        """
        dx, dy = self.grid_of(x, y)
        dx = min(max(dx, 0), self.n_states_x - 1)
        dy = min(max(dy, 0), self.n_states_y - 1)
        return self.n_states_x * dy + dx + 1

    def state_centre(self, s: int) -> tuple[float, float]:
        """Centre (x, y) of the cell of state s (1..n_states)."""
        s = int(s)
        if not 1 <= s <= self.n_states:
            raise ValueError(f"state s must be in 1..{self.n_states}, got {s}")
        dy, dx = divmod(s - 1, self.n_states_x)
        return ((dx + 1.5) * self.cell, (dy + 1.5) * self.cell)


DEFAULT_FIELD = FieldConfig()


@dataclass(frozen=True)
class RangeSensorConfig:
    """Two infrared range sensors, one on the x = 0 wall and one on the y = 0 wall.

    Parameters
    ----------
    noise_x, noise_y : float
        Standard deviation of the Gaussian reading noise (m), >= 0.
    max_range : float
        Longest reading (m), > 0; readings saturate to [0, max_range].
    """

    noise_x: float = 0.005
    noise_y: float = 0.005
    max_range: float = 3.0

    def __post_init__(self):
        for name in ("noise_x", "noise_y"):
            v = _finite(f"RangeSensorConfig.{name}", getattr(self, name))
            if v < 0:
                raise ValueError(f"RangeSensorConfig.{name} is a standard deviation and must "
                                 f"be >= 0 m, got {v}")
        if _finite("RangeSensorConfig.max_range", self.max_range) <= 0:
            raise ValueError(f"RangeSensorConfig.max_range must be > 0 m, got "
                             f"{self.max_range!r}")


class RangeSensors:
    """The platform's two infrared sensors: the robot's distance from the x and y walls.

    Parameters
    ----------
    config : RangeSensorConfig
        Noise and range.
    seed : int
        Seed of the noise generator: the same seed gives the same readings.
    """

    def __init__(self, config: RangeSensorConfig = RangeSensorConfig(), seed: int = 0):
        if not isinstance(config, RangeSensorConfig):
            raise ValueError(f"config must be a RangeSensorConfig, got {type(config).__name__}")
        self.config = config
        self._rng = np.random.default_rng(seed)

    def reseed(self, seed: int) -> None:
        self._rng = np.random.default_rng(seed)

    def read(self, x: float, y: float) -> tuple[float, float]:
        """Readings (d_x, d_y) in m for a robot at (x, y)."""
        c = self.config
        nx, ny = self._rng.standard_normal(2)
        dx = min(max(x + c.noise_x * nx, 0.0), c.max_range)
        dy = min(max(y + c.noise_y * ny, 0.0), c.max_range)
        return float(dx), float(dy)
