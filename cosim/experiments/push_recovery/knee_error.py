"""Can paper 002's sagittal balance learner carry a robot whose straight walk falls from a
knee calibration error (issue 15's third goal)?  The probe of docs/push-recovery.md's
section "The knee-error robot".

Two measurements of a robot instance (``sim/humanoid/robots/knee_error/``):

* :func:`open_loop_fall`: the untrained straight walk (phi = 0) from the start cell
  (:func:`gaitcore.sim.humanoid.drift.straight_walk`), with the torso's lean at its end
  (at the tick the fall was detected, when it fell).
* :func:`loop_falls`: the push loop's controller (:mod:`.loop`, no pushes) walking with a
  commanded step size ``s_cmd`` (0: in place, paper 002's; the straight walk's 0.07 m:
  forward), the balance learner on or off (``B_p = 0``), float or bit-true; every fall's
  lean, and how far along x the torso had come from where it was set down.

The lean is the torso's up axis in its heading frame: pitch forward +, roll to the left +
(:func:`torso_lean`).  The walker calls a fall at a tilt of 0.8 rad, so at the detection
one of the two is about 0.8 rad: a fall is *lateral* when ``|roll| > |pitch|`` there, a
fall the sagittal step size (the learner's one output) acts on only indirectly.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from gaitcore.golden.checks import check_range
from gaitcore.golden.push_controller import CONTROLLERS
from gaitcore.sim.humanoid.drift import straight_walk
from gaitcore.sim.humanoid.robot import RobotView
from gaitcore.sim.humanoid.walker import WALK_GAIT, robot_alone

from .loop import LoopConfig, push_settings, run_balance

__all__ = ["torso_lean", "Fall", "OpenLoopFall", "LoopProbe", "open_loop_fall",
           "loop_falls", "FORWARD_S_CMD"]

#: The forward walk's commanded step size: the straight walk's stride (m).
FORWARD_S_CMD = WALK_GAIT.stride


def torso_lean(xmat) -> tuple[float, float]:
    """``(pitch, roll)`` (rad) of a body whose world rotation is ``xmat`` (MuJoCo's
    row-major 3 x 3, flat or not): its up axis tilted along its heading (forward +) and
    across it (to the left +).  The heading is the body's +x axis in the floor plane."""
    m = np.asarray(xmat, dtype=np.float64).reshape(3, 3)
    up = m[:, 2]
    yaw = math.atan2(m[1, 0], m[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    return (math.atan2(up[0] * c + up[1] * s, up[2]),
            math.atan2(-up[0] * s + up[1] * c, up[2]))


@dataclass(frozen=True)
class Fall:
    """A fall's detection: run time (s), the torso's lean (rad, :func:`torso_lean`) and its
    x from where it was set down (m)."""
    t: float
    pitch: float
    roll: float
    x: float

    @property
    def lateral(self) -> bool:
        return abs(self.roll) > abs(self.pitch)


@dataclass(frozen=True)
class OpenLoopFall:
    """An untrained straight walk: fell, walking time (s), progress along x and the largest
    sideways offset on the sway-averaged path (m), the lean at its end (rad)."""
    seed: int
    fell: bool
    t: float
    x_distance: float
    max_lateral: float
    pitch: float
    roll: float

    @property
    def lateral(self) -> bool:
        return self.fell and abs(self.roll) > abs(self.pitch)


@dataclass(frozen=True)
class LoopProbe:
    """One run of the push loop's controller walking unpushed (:func:`loop_falls`).

    ``end_x``: the torso's x at the run's end, from where it was last set down (m);
    ``strides``: (mean, min, max) of the latched ``A_p`` (m); ``steps``: steps closed;
    ``controller``: the run's controller, for a next probe to continue (not a figure).
    """
    backend: str
    learn: bool
    s_cmd: float
    seed: int
    duration: float
    falls: tuple[Fall, ...]
    end_x: float
    strides: tuple[float, float, float]
    steps: int
    n_fields: int
    controller: object = field(default=None, compare=False, repr=False)

    @property
    def best_x(self) -> float:
        """The farthest any walk of the run got along x before a fall or the end (m)."""
        return max([f.x for f in self.falls] + [self.end_x])

    def row(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
             if f.name != "controller"}
        d["falls"] = [dataclasses.asdict(f) for f in self.falls]
        d["lateral_falls"] = sum(f.lateral for f in self.falls)
        d["best_x"] = self.best_x
        return d


def open_loop_fall(instance, seed: int, *, max_strides: int = 40) -> OpenLoopFall:
    """The untrained straight walk of ``instance`` (:func:`~gaitcore.sim.humanoid.drift.
    straight_walk`, unchanged) and the torso's lean where it ended."""
    model, data = robot_alone(instance, WALK_GAIT)
    w = straight_walk(instance, seed=seed, max_strides=max_strides, model_data=(model, data))
    # The walk stops in the tick its fall is detected: ``data`` holds that state.
    pitch, roll = torso_lean(data.xmat[RobotView(model).torso_id])
    return OpenLoopFall(seed, w.fell, float(w.result.t[-1]), w.x_distance, w.max_lateral,
                        pitch, roll)


def loop_falls(instance, *, s_cmd: float, learn: bool = True, backend: str = "float",
               duration: float = 30.0, seed: int = 0, config: LoopConfig | None = None,
               controller=None) -> LoopProbe:
    """The push loop's controller on ``backend`` (``"float"`` or ``"fixed"``) walking
    ``instance`` unpushed for ``duration`` s with commanded step size ``s_cmd`` (m, within
    the stride's limit), the balance learner on (``learn``) or off.  ``config``: the loop's
    other settings (default :class:`~.loop.LoopConfig`'s; its pushes, duration, learn and
    backend are replaced).  ``controller``: continue the controller of an earlier probe
    (:attr:`LoopProbe.controller`, its map kept), made with the same settings."""
    if backend not in CONTROLLERS:
        raise ValueError(f"backend must be one of {', '.join(CONTROLLERS)}, got {backend!r}")
    if not isinstance(learn, bool):
        raise ValueError(f"learn must be True or False, got {learn!r}")
    cfg = dataclasses.replace(config or LoopConfig(), duration=duration, push_times=(),
                              learn=learn, backend=backend)
    settings = push_settings(cfg)
    s_cmd = check_range("s_cmd", s_cmd, -settings.limit, settings.limit, unit="m")
    settings = dataclasses.replace(settings, s_cmd=s_cmd)
    if controller is None:
        controller = CONTROLLERS[backend](settings)
    elif controller.kind != backend or controller.settings != settings:
        raise ValueError("controller: made with other settings than this probe's "
                         "(backend, s_cmd, learn and the loop's config must match)")
    lean: dict[int, tuple[float, float, float]] = {}
    view = None

    def on_tick(model, data, t):
        nonlocal view
        view = view or RobotView(model)
        lean[round(t / cfg.gait().dt)] = (*torso_lean(data.xmat[view.torso_id]),
                                          float(data.xpos[view.torso_id][0]))

    run = run_balance(cfg, seed, instance=instance, controller=controller, keep_maps=False,
                      on_tick=on_tick)
    # A fall is detected before its tick's physics: the tick before holds its state (none
    # when it fell in the first tick after a set-down).  The robot is set down at x = 0
    # (and the seeded few mm).
    none = (math.nan,) * 3
    falls = tuple(Fall(float(t), *lean.get(round(t / cfg.gait().dt) - 1, none))
                  for t in run.falls)
    strides = [s.stride for s in run.steps] or [0.0]
    return LoopProbe(backend, learn, s_cmd, seed, float(duration), falls,
                     lean[max(lean)][2],
                     (float(np.mean(strides)), float(min(strides)), float(max(strides))),
                     len(run.steps), run.n_fields, controller)
