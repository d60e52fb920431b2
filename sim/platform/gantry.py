"""The automatic training platform's controller (paper 000, section 2.2 and 3, Fig. 9).

It cycles through four states, logging every change:

``START``
    The robot hangs on the rope above the start cell; the gantry lowers it at the constant
    speed w_C.  Eq. 13 does this by itself: hanging, the marker is a rope length below the
    camera and looks small (area < area_min: put down); once the feet stand on the floor
    the head stops, the camera keeps coming down and the area grows into the band
    [area_min, area_max].  When it has stayed in the band for ``settle_time`` the robot
    stands, the rope is slack, and the platform switches to ``OPERATION``.
``OPERATION``
    The gantry follows the robot: horizontal velocity by PD on the marker's pixel errors
    (eq. 11-12), vertical velocity by the marker area against the band (eq. 13).  The two
    infrared sensors give the robot's position; at the target, in danger or on a fall the
    platform switches to ``END``.
``END``
    The gantry keeps following horizontally and lifts at w_C until the camera is at
    ``lift_height``: the rope goes taut and the robot is pulled up off the floor.
``RETURN``
    The gantry carries the hanging robot back over the start cell (position control on its
    slide encoders), waits for the swing to die down, and switches to ``START``.

Our reading of eq. 13 (the OCR garbles its conditions): a marker larger than area_max means
the camera is too close, so the gantry goes up at w_C; smaller than area_min, it goes down at
w_C; in between it holds.  The area bounds are set from the wanted camera-to-marker distance
band via the camera model, so they follow the camera's resolution.

The controller runs at the camera's frame rate and holds its velocity commands between
frames; call :meth:`Platform.update` every control tick.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from enum import Enum

import mujoco
import numpy as np

from gaitcore.sim.platform.field import (DEFAULT_FIELD, FieldConfig, RangeSensorConfig,
                                         RangeSensors, Region)
from gaitcore.sim.platform.scene import SceneHandles
from gaitcore.sim.platform.tracking import CameraConfig, IdealTracker, Measurement, make_tracker

__all__ = ["PlatformState", "PlatformConfig", "PlatformEvent", "Platform"]

log = logging.getLogger(__name__)

# Time constant (s) of the slow average taken out of the marker error on the way back.
_SWING_WASHOUT = 1.5


class PlatformState(Enum):
    START = "start"
    OPERATION = "operation"
    END = "end"
    RETURN = "return"


@dataclass(frozen=True)
class PlatformConfig:
    """Gains and set points of the platform controller (SI units, pixels for the image).

    Parameters
    ----------
    kp : float
        Proportional gain of eq. 11-12 ((m/s) per pixel of error), >= 0.
    kd : float
        Derivative gain of eq. 11-12 ((m/s) per pixel/s), >= 0.
    omega_c : float
        Constant vertical speed w_C of eq. 13 (m/s), > 0.
    follow_depth : tuple of float
        Camera-to-marker distance band (near, far) in m kept while the robot walks; it sets
        area_max (near) and area_min (far) of eq. 13.  far must be shorter than the rope.
    lift_height : float
        Camera height at which the end state has lifted the robot (m).
    return_speed : float
        Top speed carrying the robot back to the start (m/s), > 0.
    return_gain : float
        Position gain of the return (1/s), > 0.
    settle_time : float
        How long the robot must hang still over the start (return), or stand with the marker
        in the area band (start), before the next state (s), >= 0.
    """

    kp: float = 0.05
    kd: float = 0.001
    omega_c: float = 0.12
    follow_depth: tuple[float, float] = (0.25, 0.30)
    lift_height: float = 1.0
    return_speed: float = 0.35
    return_gain: float = 2.0
    settle_time: float = 0.5

    def __post_init__(self):
        for name in ("kp", "kd", "settle_time"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"PlatformConfig.{name} must be finite and >= 0, got {v!r}")
        for name in ("omega_c", "lift_height", "return_speed", "return_gain"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"PlatformConfig.{name} must be finite and > 0, got {v!r}")
        near, far = self.follow_depth
        if not 0 < near < far:
            raise ValueError(f"PlatformConfig.follow_depth must be (near, far) with "
                             f"0 < near < far m, got {self.follow_depth!r}")


@dataclass(frozen=True)
class PlatformEvent:
    """One state change: when, from what, to what, why, and where the robot was."""

    time: float
    source: PlatformState | None
    target: PlatformState
    reason: str
    robot_xy: tuple[float, float]
    gantry_xyz: tuple[float, float, float]


@dataclass
class _Pd:
    previous: float | None = None

    def __call__(self, err: float, dt: float, kp: float, kd: float) -> float:
        rate = 0.0 if self.previous is None else (err - self.previous) / dt
        self.previous = err
        return kp * err + kd * rate


class Platform:
    """Controller of the gantry in a training scene.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        A scene from :func:`gaitcore.sim.platform.scene.build_scene_mjcf`.
    config : PlatformConfig
        Gains and set points.
    tracking : str
        ``"ideal"`` (default, no rendering) or ``"camera"`` (rendered image, HSV).
    camera : CameraConfig
        Resolution and frame rate of the gantry camera.
    field : FieldConfig
        The field (regions, start cell).
    sensors : RangeSensorConfig
        Noise of the infrared sensors.
    seed : int
        Seed of the sensor noise.

    Attributes
    ----------
    state : PlatformState
    events : list of PlatformEvent
        Every state change since construction.
    reading : tuple of float
        Latest infrared readings (d_x, d_y) in m.
    region : Region
        Region of the latest reading.
    end_reason : str or None
        Why the last operation ended ("target", "danger", "fall").
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData,
                 config: PlatformConfig = PlatformConfig(), tracking: str = "ideal",
                 camera: CameraConfig = CameraConfig(), field: FieldConfig = DEFAULT_FIELD,
                 sensors: RangeSensorConfig = RangeSensorConfig(), seed: int = 0):
        if not isinstance(config, PlatformConfig):
            raise ValueError(f"config must be a PlatformConfig, got {type(config).__name__}")
        self.model, self.data = model, data
        self.config = config
        self.field = field
        self.handles = SceneHandles(model)
        if config.follow_depth[1] >= self.handles.rope_length:
            raise ValueError(f"PlatformConfig.follow_depth far end {config.follow_depth[1]} m "
                             f"must be shorter than the rope ({self.handles.rope_length} m), "
                             f"or the rope is never slack while the robot walks")
        self.tracker = make_tracker(tracking, model, camera, self.handles)
        # Area bounds always come from the camera model, also when the camera mode measures.
        projector = IdealTracker(model, camera, self.handles)
        self.area_max = projector.marker_area(config.follow_depth[0])
        self.area_min = projector.marker_area(config.follow_depth[1])
        self.frame_dt = 1.0 / camera.fps
        self.sensors = RangeSensors(sensors, seed)
        self.events: list[PlatformEvent] = []
        self.state: PlatformState | None = None
        self.end_reason: str | None = None
        self.measurement = Measurement(False, 0.0, 0.0, 0.0)
        self.reading = (0.0, 0.0)
        self.region = Region.NORMAL
        self.operation_start = 0.0
        self._pd = (_Pd(), _Pd())
        self._next_frame = -math.inf
        self._still_since: float | None = None
        self._swing_ref = np.zeros(2)
        self._command = [0.0, 0.0, 0.0]
        act = self.handles.gantry_act
        contiguous = bool(np.all(np.diff(act) == 1))
        self._act = slice(int(act[0]), int(act[-1]) + 1) if contiguous else act
        self._vmax = tuple(float(v) for v in model.actuator_ctrlrange[act, 1])

    # -- state changes ---------------------------------------------------------------
    def _robot_xy(self) -> tuple[float, float]:
        p = self.data.xpos[self.handles.torso]
        return float(p[0]), float(p[1])

    def _enter(self, state: PlatformState, reason: str) -> None:
        g = self.handles.gantry_pos(self.data)
        event = PlatformEvent(float(self.data.time), self.state, state, reason,
                              self._robot_xy(), (float(g[0]), float(g[1]), float(g[2])))
        self.events.append(event)
        log.info("t=%.2f s platform %s -> %s (%s)", event.time,
                 event.source.value if event.source else "-", state.value, reason)
        self.state = state
        self._still_since = None
        self._next_frame = -math.inf
        self._swing_ref = np.zeros(2)
        self._pd = (_Pd(), _Pd())
        if state is PlatformState.OPERATION:
            self.operation_start = float(self.data.time)
            self.end_reason = None

    def begin_start(self, reason: str = "suspended over the start cell") -> None:
        """Enter ``START``: the robot is hanging over the start cell, lower it."""
        self._enter(PlatformState.START, reason)

    def begin_operation(self, reason: str = "robot placed on the start cell") -> None:
        """Enter ``OPERATION`` directly (the robot was placed standing, the rope slack).

        Already in ``OPERATION`` (the start state has just set the robot down), this only
        restarts the episode clock and the frame clock: the walker's reset sets the
        simulation time back to zero.
        """
        self._read_sensors()
        if self.state is PlatformState.OPERATION:
            self.operation_start = float(self.data.time)
            self._next_frame = -math.inf
            self._pd = (_Pd(), _Pd())
            log.debug("t=%.2f s platform operation restarts (%s)", self.data.time, reason)
            return
        self._enter(PlatformState.OPERATION, reason)

    def end(self, reason: str) -> None:
        """End the operation now (``reason`` e.g. "target", "danger", "fall")."""
        if self.state is PlatformState.OPERATION:
            self.end_reason = reason
            self._enter(PlatformState.END, reason)

    @property
    def elapsed(self) -> float:
        """Seconds since the current (or last) operation began: t of reward eq. 21."""
        return float(self.data.time) - self.operation_start

    # -- control ---------------------------------------------------------------------
    def _read_sensors(self) -> None:
        x, y = self._robot_xy()
        self.reading = self.sensors.read(x, y)
        self.region = self.field.region(*self.reading)

    def _follow_xy(self, m: Measurement) -> tuple[float, float]:
        if not m.found:
            return 0.0, 0.0
        c = self.config
        return (self._pd[0](m.x_err, self.frame_dt, c.kp, c.kd),
                self._pd[1](m.y_err, self.frame_dt, c.kp, c.kd))

    def _eq13(self, m: Measurement) -> float:
        if not m.found:
            return 0.0
        if m.area > self.area_max:
            return self.config.omega_c
        if m.area < self.area_min:
            return -self.config.omega_c
        return 0.0

    def _held(self, condition: bool, now: float) -> bool:
        """True once ``condition`` has held for settle_time without a break."""
        if not condition:
            self._still_since = None
            return False
        if self._still_since is None:
            self._still_since = now
        return now - self._still_since >= self.config.settle_time

    def update(self, fallen: bool = False) -> None:
        """Advance the controller to the data's time and write the gantry's velocity commands.

        Parameters
        ----------
        fallen : bool
            The robot has fallen (from the walker); ends an operation.
        """
        if self.state is None:
            raise RuntimeError("Platform.update called before begin_start() or "
                               "begin_operation()")
        now = float(self.data.time)
        if now + 1e-9 >= self._next_frame:
            # Frames on a fixed clock (not "now + dt"), so that the rate stays the camera's
            # when the control tick does not divide the frame period.
            self._next_frame += self.frame_dt
            if self._next_frame <= now:
                self._next_frame = now + self.frame_dt
            self._frame(now, fallen)
        self.data.ctrl[self._act] = self._command

    def _frame(self, now: float, fallen: bool) -> None:
        # Plain floats, not small numpy arrays: this runs 30 times a simulated second in
        # every training episode, and in ideal mode it is most of the platform's cost.
        c = self.config
        m = self.measurement = self.tracker.measure(self.data)
        gantry = self.handles.gantry_pos(self.data)
        cmd = [0.0, 0.0, 0.0]
        if self.state is PlatformState.START:
            cmd[2] = self._eq13(m) if m.found else -c.omega_c
            if self._held(m.found and self.area_min <= m.area <= self.area_max, now):
                self.begin_operation("robot standing on the start cell, rope slack")
                cmd[2] = 0.0
        elif self.state is PlatformState.OPERATION:
            cmd[0], cmd[1] = self._follow_xy(m)
            cmd[2] = self._eq13(m)
            self._read_sensors()
            if self.region is Region.TARGET:
                self.end("target")
            elif self.region is Region.DANGER:
                self.end("danger")
            elif fallen:
                self.end("fall")
        elif self.state is PlatformState.END:
            cmd[0], cmd[1] = self._follow_xy(m)
            cmd[2] = c.omega_c
            if gantry[2] >= c.lift_height:
                cmd = [0.0, 0.0, 0.0]
                self._enter(PlatformState.RETURN, "robot lifted off the floor")
        elif self.state is PlatformState.RETURN:
            target = np.array(self.field.start)
            err = target - gantry[:2]
            v = c.return_gain * err
            speed = float(np.hypot(*v))
            if speed > c.return_speed:
                v *= c.return_speed / speed
            # Chasing the marker as in operation (eq. 11-12) damps the hanging robot's
            # swing: the rope's top moves the way the robot swings.  Only the swing is
            # chased, the marker's error less its slow average (a washout), so that a robot
            # hanging a little off-centre does not hold the gantry off the start.
            if m.found:
                self._swing_ref += (np.array([m.x_err, m.y_err]) - self._swing_ref) * \
                    min(1.0, self.frame_dt / _SWING_WASHOUT)
                swing = Measurement(True, m.x_err - self._swing_ref[0],
                                    m.y_err - self._swing_ref[1], m.area)
            else:
                swing = m
            fx, fy = self._follow_xy(swing)
            cmd = [float(v[0]) + fx, float(v[1]) + fy,
                   c.return_gain * (c.lift_height - float(gantry[2]))]
            marker_v = self._marker_speed()
            if self._held(float(np.hypot(*err)) < 0.005 and marker_v < 0.03, now):
                self.begin_start("over the start cell, swing settled")
        self._command = [min(max(v, -lim), lim) for v, lim in zip(cmd, self._vmax)]

    def _marker_speed(self) -> float:
        """Horizontal speed of the marker relative to the gantry (m/s): the swing."""
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE,
                                 self.handles.marker_site, vel, 0)
        gantry_v = self.data.qvel[self.handles.gantry_dof]
        return float(np.hypot(vel[3] - gantry_v[0], vel[4] - gantry_v[1]))

    def close(self) -> None:
        self.tracker.close()
