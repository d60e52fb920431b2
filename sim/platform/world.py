"""A robot in the training scene under the platform: what an environment and the closed loop share.

The world holds the compiled scene, the robot's driver and the platform controller, and
does what both the Gymnasium environment and the closed-loop plant need: set the robot down
on the start cell (directly, or by the platform's lift, carry and lower), one control tick
of robot and platform, and the state of the cell the sensors place the robot in.

The driver is the robot's own (e.g. :class:`gaitcore.sim.humanoid.walker.Walker`); the world
uses only ``seed``, ``reset(x, y, yaw)``, ``tick()``, ``step_goals(goals, rng)``,
``hold_home()``, ``fallen()``, ``torso_xy()`` and ``torso_yaw()`` of it.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from gaitcore.sim.platform.field import DEFAULT_FIELD, FieldConfig, RangeSensorConfig
from gaitcore.sim.platform.gantry import Platform, PlatformConfig, PlatformState
from gaitcore.sim.platform.scene import DEFAULT_GANTRY, GantryConfig, build_scene_mjcf
from gaitcore.sim.platform.tracking import CameraConfig

__all__ = ["TrainingWorld"]

# Longest the platform may take to lift, carry back and lower the robot (s of sim time).
_CYCLE_TIMEOUT = 60.0


class TrainingWorld:
    """A robot, the training scene around it and the platform over it.

    Parameters
    ----------
    robot_xml : str
        The robot's MJCF (a free root body ``torso`` and a site ``head_marker``).
    make_driver : callable
        ``make_driver(model, data)``: the robot's driver in the compiled scene.
    field, sensors, platform, gantry, tracking, camera
        As :class:`~gaitcore.sim.platform.gantry.Platform` and
        :func:`~gaitcore.sim.platform.scene.build_scene_mjcf` take them.
    """

    def __init__(self, robot_xml: str, make_driver: Callable, *,
                 field: FieldConfig = DEFAULT_FIELD,
                 sensors: RangeSensorConfig = RangeSensorConfig(),
                 platform: PlatformConfig = PlatformConfig(),
                 gantry: GantryConfig = DEFAULT_GANTRY, tracking: str = "ideal",
                 camera: CameraConfig = CameraConfig()):
        self.field = field
        self.model = mujoco.MjModel.from_xml_string(
            build_scene_mjcf(robot_xml, field=field, gantry=gantry))
        self.data = mujoco.MjData(self.model)
        self.driver = make_driver(self.model, self.data)
        self.platform = Platform(self.model, self.data, platform, tracking=tracking,
                                 camera=camera, field=field, sensors=sensors)
        self.handles = self.platform.handles
        #: Called with no arguments after every control tick of :meth:`tick` and
        #: :meth:`carry_back` (filming, logging); None for nothing.
        self.on_tick = None
        self._placed = False

    @property
    def placed(self) -> bool:
        """The robot has been set down on the start cell at least once."""
        return self._placed

    def carry_back(self) -> None:
        """Run the platform until it has lifted the robot, carried it to the start cell and
        set it down (state ``OPERATION`` again)."""
        p = self.platform
        if p.state is PlatformState.OPERATION:
            p.end("reset")
        deadline = self.data.time + _CYCLE_TIMEOUT
        while p.state is not PlatformState.OPERATION:
            if self.data.time > deadline:
                raise RuntimeError(f"the platform did not bring the robot back within "
                                   f"{_CYCLE_TIMEOUT} s (stuck in state {p.state.value})")
            self.driver.hold_home()
            p.update()
            if self.on_tick is not None:
                self.on_tick()

    def set_down(self, driver_seed: int, sensor_seed: int, *, by_platform: bool) -> None:
        """Start an episode: reseed the sensors, set the robot down and begin operation.

        ``by_platform`` (after the first episode): the platform lifts the robot where it is,
        carries it back and lowers it, and the driver restarts where it was set down;
        otherwise the robot stands directly on the start cell.
        """
        self.platform.sensors.reseed(sensor_seed)
        d = self.driver
        if by_platform and self._placed:
            self.carry_back()
            x, y = (float(v) for v in d.torso_xy())
            yaw = float(d.torso_yaw())
        else:
            (x, y), yaw = self.field.start, self.field.start_yaw
        d.seed = driver_seed
        d.reset(x, y, yaw)
        self._gantry_over_robot()
        self.platform.begin_operation("robot set down on the start cell" if self._placed else
                                      "robot placed on the start cell")
        self._placed = True

    def tick(self, leg_goals=None, rng: np.random.Generator | None = None) -> bool:
        """One control tick: the driver's own (open loop) or with ``leg_goals`` from a
        controller (dithered by ``rng``), then the platform.  Returns whether the robot fell."""
        if leg_goals is None:
            self.driver.tick()
        else:
            self.driver.step_goals(leg_goals, rng)
        fell = self.driver.fallen()
        self.platform.update(fallen=fell)
        if self.on_tick is not None:
            self.on_tick()
        return fell

    @property
    def operating(self) -> bool:
        """The platform is following a walking robot (no end reached yet)."""
        return self.platform.state is PlatformState.OPERATION

    def state(self) -> int:
        """The state (1..60) of the cell nearest to the sensors' reading."""
        return self.field.nearest_state(*self.platform.reading)

    def _gantry_over_robot(self) -> None:
        """Put the camera over the marker, in the middle of the follow band."""
        near, far = self.platform.config.follow_depth
        mk = self.handles.marker_pos(self.data)
        self.handles.set_gantry(self.data, mk[0], mk[1], mk[2] + 0.5 * (near + far))
        mujoco.mj_forward(self.model, self.data)

    def close(self) -> None:
        self.platform.close()
