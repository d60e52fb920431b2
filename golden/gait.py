"""Six-phase oscillator gait of paper 000 (eq. 14-18, Table 3): parameters and float model.

A walk is a start mode (p1, p2, once), any number of gait cycles (p3, p4) and an end mode
(p5, p6, once).  Every coordinate of the waist P_W and the ankles P_LA, P_RA follows, within
one phase, ``v(u) = A + B * f(u)`` where ``u = tau / T_p`` runs from 0 to 1 over the phase
and ``f`` is one of a handful of sinusoids (:class:`Basis`).  ``A`` and ``B`` are set at the
phase start from where the coordinate is and where it must go (:func:`phase_plan`), so a
new stride length or turning direction never makes a jump.  With constant commands this is
exactly a sub-oscillator ``rho * sin(omega * t + delta)`` plus a starting point, as in
eq. 14-16; docs/gait.md gives our reading of Table 3 in those terms.

Frames and units (SI): ``+x`` forward, ``+y`` left, ``+z`` up.  The waist P_W is the
displacement of the waist from its rest point; the ankles are given in the same
body-fixed frame whose origin is the waist's rest point, so the hip-to-ankle vector for the
inverse kinematics is ``P_A - P_W - (0, +-d^y, 0)``.  Hip yaw is in radians, positive turns
the foot to the left (counter-clockwise seen from above).  The turning command phi is in
**degrees of hip yaw** (:data:`~gaitcore.golden.shared.actions.PHI_UNIT`): a gait cycle
commanded with phi turns the robot by about phi degrees.

This module is the float golden model; :mod:`gaitcore.golden.gait_bittrue` follows the same
plan with integer codes, and :mod:`gaitcore.hdl.oscillator` is the hardware.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple, Sequence

import numpy as np

from gaitcore.golden.checks import check_range
from gaitcore.golden.shared.actions import PHI_UNIT
from gaitcore.golden.shared.geometry import DEFAULT_LEG

__all__ = [
    "DEFAULT_TOML",
    "GaitParams", "GaitSample", "FloatGait", "Basis", "Kind", "Coord", "PhaseInfo",
    "PHASES", "phase_plan", "eval_basis", "trajectory", "drive", "samples_to_arrays",
    "heading_from_yaw", "world_frame", "yaw_split", "Sequencer", "StrideValues",
    "REPLAN_MODES", "basis_slope", "hermite_replan",
]

#: Default parameters shipped with the package (equal to ``GaitParams()``).
DEFAULT_TOML = Path(__file__).with_name("gait_default.toml")


@dataclass(frozen=True)
class GaitParams:
    """Parameters of the oscillator gait (paper 000, Table 3), validated on creation.

    Parameters
    ----------
    period : float
        Step period T (s): a gait-cycle phase lasts T, a start/end phase T/2.  T is
        realised as ``2 * ticks_half`` control ticks (rounded); range (0, 2].
    stride : float
        Stride S^G (m): how far a swing foot moves over the floor in one gait-cycle phase;
        the body advances S^G per gait cycle.  The start and end steps are S^G/2.
        Range [0, ``max_stride``).
    sway_y : float
        Lateral CoM sway S_Wy (m), range [0, d^y + sole width / 2].
    sway_x : float
        Sagittal CoM oscillation S_Wx (m), range [-0.05, 0.05].
    bob_z : float
        Vertical CoM oscillation H_W (m), range [0, 0.03].
    lift_start, lift_gait, lift_end : float
        Swing-foot lift H^S (p2), H^G (p3, p4), H^E (p5) (m); each in [0, ``max_lift``).
    hip_y : float
        d^y (m): waist centre to hip, half the hip spacing; range (0, 0.2].
    height : float
        d^z (m): hip to ankle when standing; range (min reach, reach) of the leg.
    tick_rate : float
        Control ticks per second (Hz), range [50, 1000].
    phi_max : float
        Largest accepted |phi| (degrees of hip yaw), range (0, 30].
    """

    period: float = 0.44
    stride: float = 0.07
    sway_y: float = 0.02
    sway_x: float = 0.0
    bob_z: float = 0.0
    lift_start: float = 0.015
    lift_gait: float = 0.018
    lift_end: float = 0.015
    hip_y: float = DEFAULT_LEG.hip_spacing / 2
    height: float = 0.19
    tick_rate: float = 100.0
    phi_max: float = 10.0

    def __post_init__(self):
        leg = DEFAULT_LEG
        check_range("tick_rate", self.tick_rate, 50.0, 1000.0, unit="Hz")
        check_range("period", self.period, 0.0, 2.0, lo_open=True, unit="s")
        if self.ticks_half < 2:
            raise ValueError(f"period must give at least 4 ticks per gait phase at "
                             f"tick_rate {self.tick_rate:g} Hz, i.e. be >= "
                             f"{3.5 / self.tick_rate:g} s, got {self.period!r}")
        check_range("hip_y", self.hip_y, 0.0, 0.2, lo_open=True, unit="m")
        check_range("height", self.height, leg.min_reach, leg.reach, lo_open=True,
                     hi_open=True, unit="m")
        check_range("bob_z", self.bob_z, 0.0, 0.03, unit="m")
        check_range("sway_x", self.sway_x, -0.05, 0.05, unit="m")
        check_range("sway_y", self.sway_y, 0.0, self.hip_y + leg.sole_width / 2, unit="m")
        for name in ("lift_start", "lift_gait", "lift_end"):
            check_range(name, getattr(self, name), 0.0, self.max_lift, hi_open=True,
                         unit="m (the ankle must stay below the hip)")
        check_range("stride", self.stride, 0.0, self.max_stride, hi_open=True,
                     unit="m (leg reach)")
        check_range("phi_max", self.phi_max, 0.0, 30.0, lo_open=True, unit=PHI_UNIT)

    # --- derived figures -----------------------------------------------------------------
    @property
    def ticks_half(self) -> int:
        """Ticks of a start/end phase (T/2)."""
        return int(math.floor(self.period * self.tick_rate / 2 + 0.5))

    @property
    def ticks_gait(self) -> int:
        """Ticks of a gait-cycle phase (T)."""
        return 2 * self.ticks_half

    @property
    def dt(self) -> float:
        """Control tick (s)."""
        return 1.0 / self.tick_rate

    @property
    def max_lift(self) -> float:
        """Lifts must stay below this (m): the ankle may not reach the hip's fold limit."""
        return self.height - self.bob_z - DEFAULT_LEG.min_reach - 0.02

    @property
    def max_stride(self) -> float:
        """Strides must stay below this (m): the stance leg at +-S/4 must reach the floor.

        The longest hip-to-ankle vector is ``(S/4 + |S_Wx|, S_Wy, d^z + H_W)``.
        """
        r2 = DEFAULT_LEG.reach ** 2 - self.sway_y ** 2 - (self.height + self.bob_z) ** 2
        if r2 <= 0:
            return 0.0
        return 4 * (math.sqrt(r2) - abs(self.sway_x))

    def check_phi(self, phi) -> float:
        return check_range("phi", phi, -self.phi_max, self.phi_max, unit=PHI_UNIT)

    def check_stride(self, length, lift) -> tuple[float, float]:
        """A step command: ``length`` signed (a negative stride steps backwards, as a
        balance learner may ask), ``|length| < max_stride``; ``0 <= lift < max_lift``."""
        s = check_range("stride length", length, -self.max_stride, self.max_stride,
                        lo_open=True, hi_open=True, unit="m")
        h = check_range("lift", lift, 0.0, self.max_lift, hi_open=True, unit="m")
        return s, h

    # --- files ---------------------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | Path) -> "GaitParams":
        """Load parameters from a flat TOML file; unknown keys are refused."""
        path = Path(path)
        with open(path, "rb") as f:
            try:
                data = tomllib.load(f)
            except tomllib.TOMLDecodeError as exc:
                raise ValueError(f"{path}: not valid TOML: {exc}") from None
        return cls.from_dict(data, source=str(path))

    @classmethod
    def from_dict(cls, data: dict, source: str = "parameters") -> "GaitParams":
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"{source}: unknown gait parameter(s) {', '.join(unknown)}; "
                             f"valid keys: {', '.join(sorted(known))}")
        return cls(**data)

    def to_toml(self) -> str:
        return "".join(f"{f.name} = {getattr(self, f.name)!r}\n"
                       for f in dataclasses.fields(self))

    def replace(self, **changes) -> "GaitParams":
        return dataclasses.replace(self, **changes)


# --- the phase plan ----------------------------------------------------------------------

class Coord(enum.IntEnum):
    """The eleven output coordinates, in payload order."""
    WX = 0
    WY = 1
    WZ = 2
    LX = 3
    LY = 4
    LZ = 5
    LYAW = 6
    RX = 7
    RY = 8
    RZ = 9
    RYAW = 10


class Basis(enum.IntEnum):
    """Shapes ``f(u)`` over one phase, ``u`` in [0, 1]."""
    S_QTR = 0   # sin(pi u / 2): rise from v0 to v1, ends with zero slope
    C_QTR = 1   # cos(pi u / 2): fall from v0 to v1, starts with zero slope
    S_HALF = 2  # sin(pi u): a bump (lift, CoM sway in a gait phase)
    C_HALF = 3  # cos(pi u): half-cosine blend from v0 to v1
    S_FULL = 4  # sin(2 pi u): one full wave (CoM x and z in a gait phase)


class Kind(enum.IntEnum):
    """How ``A`` and ``B`` follow from the start value ``v0`` and the phase's operand."""
    WAVE = 0   # A = v0, B = amplitude; v0 is where the coordinate ends again
    RISE = 1   # S_QTR from v0 to target: A = v0, B = target - v0
    FALL = 2   # C_QTR from v0 to target: A = target, B = v0 - target
    BLEND = 3  # C_HALF from v0 to target: A = (v0 + target)/2, B = (v0 - target)/2



class PhaseInfo(NamedTuple):
    number: int        # 1..6
    mode: str          # "start", "gait", "end"
    swing: str | None  # "L", "R" or None
    half: bool         # lasts T/2 (start/end) rather than T


PHASES = {
    1: PhaseInfo(1, "start", None, True),
    2: PhaseInfo(2, "start", "R", True),
    3: PhaseInfo(3, "gait", "L", False),
    4: PhaseInfo(4, "gait", "R", False),
    5: PhaseInfo(5, "end", "L", True),
    6: PhaseInfo(6, "end", None, True),
}


class StrideValues(NamedTuple):
    """Operands of the plan, in the number domain of the model using it (floats or codes).

    ``quarter`` is S/4 of the current stride; ``yaw3``/``yaw7`` are 0.3 and 0.7 of the
    latched |phi| as hip yaw (radians or yaw codes); ``phi_sign`` is -1, 0 or +1.
    """
    quarter: object
    lift_start: object
    lift_gait: object
    lift_end: object
    sway_x: object
    sway_y: object
    bob_z: object
    yaw3: object
    yaw7: object
    phi_sign: int


def _yaw_targets(phase: int, v: StrideValues):
    """Hip-yaw targets (left, right) at the end of a phase: eq. 17-18.

    The foot on the turning side swings first and both hips ramp to the 3:7 split during
    that swing; the next step ramps them back to zero.  Left turn: ramp in p3, back in p4.
    Right turn: ramp in p4, back in the next p3 (or in p5 at the end of the walk).
    """
    zero = v.yaw3 * 0
    if phase == 3 and v.phi_sign > 0:
        return v.yaw3, -v.yaw7
    if phase == 4 and v.phi_sign < 0:
        return v.yaw7, -v.yaw3
    return zero, zero


def phase_plan(phase: int, v: StrideValues) -> list[tuple[Kind, Basis, object]]:
    """What each coordinate does in ``phase``: ``(kind, basis, operand)`` per :class:`Coord`.

    The operand is the target for RISE/FALL/BLEND and the amplitude for WAVE.  Works on
    floats and on integer codes alike (only +, - and unary minus are used).
    """
    zero = v.quarter * 0
    hold = (Kind.WAVE, Basis.S_HALF, zero)
    plan = [hold] * len(Coord)
    W = Kind.WAVE
    if phase == 1:
        plan[Coord.WY] = (Kind.RISE, Basis.S_QTR, v.sway_y)
        plan[Coord.WZ] = (W, Basis.S_HALF, -v.bob_z)
    elif phase == 2:
        plan[Coord.WX] = (W, Basis.S_HALF, v.sway_x)
        plan[Coord.WY] = (Kind.FALL, Basis.C_QTR, zero)
        plan[Coord.WZ] = (W, Basis.S_HALF, v.bob_z)
        plan[Coord.LX] = (Kind.RISE, Basis.S_QTR, -v.quarter)
        plan[Coord.RX] = (Kind.RISE, Basis.S_QTR, v.quarter)
        plan[Coord.RZ] = (W, Basis.S_HALF, v.lift_start)
    elif phase in (3, 4):
        left_swings = phase == 3
        plan[Coord.WX] = (W, Basis.S_FULL, -v.sway_x)
        plan[Coord.WY] = (W, Basis.S_HALF, -v.sway_y if left_swings else v.sway_y)
        plan[Coord.WZ] = (W, Basis.S_FULL, -v.bob_z)
        plan[Coord.LX] = (Kind.BLEND, Basis.C_HALF, v.quarter if left_swings else -v.quarter)
        plan[Coord.RX] = (Kind.BLEND, Basis.C_HALF, -v.quarter if left_swings else v.quarter)
        plan[Coord.LZ if left_swings else Coord.RZ] = (W, Basis.S_HALF, v.lift_gait)
        yl, yr = _yaw_targets(phase, v)
        plan[Coord.LYAW] = (Kind.BLEND, Basis.C_HALF, yl)
        plan[Coord.RYAW] = (Kind.BLEND, Basis.C_HALF, yr)
    elif phase == 5:
        plan[Coord.WX] = (W, Basis.S_HALF, -v.sway_x)
        plan[Coord.WY] = (Kind.RISE, Basis.S_QTR, -v.sway_y)
        plan[Coord.WZ] = (W, Basis.S_HALF, -v.bob_z)
        plan[Coord.LX] = (Kind.FALL, Basis.C_QTR, zero)
        plan[Coord.RX] = (Kind.FALL, Basis.C_QTR, zero)
        plan[Coord.LZ] = (W, Basis.S_HALF, v.lift_end)
        plan[Coord.LYAW] = (Kind.BLEND, Basis.C_HALF, zero)
        plan[Coord.RYAW] = (Kind.BLEND, Basis.C_HALF, zero)
    elif phase == 6:
        plan[Coord.WY] = (Kind.FALL, Basis.C_QTR, zero)
        plan[Coord.WZ] = (W, Basis.S_HALF, v.bob_z)
    else:
        raise ValueError(f"phase must be in 1..6, got {phase!r}")
    return plan


def eval_basis(basis: Basis, u):
    """The float shape ``f(u)`` (scalar or array)."""
    if basis == Basis.S_QTR:
        return np.sin(0.5 * np.pi * u)
    if basis == Basis.C_QTR:
        return np.cos(0.5 * np.pi * u)
    if basis == Basis.S_HALF:
        return np.sin(np.pi * u)
    if basis == Basis.C_HALF:
        return np.cos(np.pi * u)
    if basis == Basis.S_FULL:
        return np.sin(2 * np.pi * u)
    raise ValueError(f"unknown basis {basis!r}")


def basis_slope(basis: Basis, u):
    """``df/du`` of the float shape (scalar or array)."""
    if basis == Basis.S_QTR:
        return 0.5 * np.pi * np.cos(0.5 * np.pi * u)
    if basis == Basis.C_QTR:
        return -0.5 * np.pi * np.sin(0.5 * np.pi * u)
    if basis == Basis.S_HALF:
        return np.pi * np.cos(np.pi * u)
    if basis == Basis.C_HALF:
        return -np.pi * np.sin(np.pi * u)
    if basis == Basis.S_FULL:
        return 2 * np.pi * np.cos(2 * np.pi * u)
    raise ValueError(f"unknown basis {basis!r}")


def hermite_replan(u0: float, x0: float, m0: float, target: float, u: float):
    """A coordinate re-planned at ``u0`` (mid-phase): ``(value, slope)`` at ``u`` in
    [u0, 1] of the cubic that leaves ``x0`` at ``u0`` with slope ``m0`` (per unit of u)
    and ends at ``target`` at ``u = 1`` with slope 0, as a blend ends (so the next phase,
    which starts from rest, joins it with position and velocity continuous)."""
    span = 1.0 - u0
    s = (u - u0) / span
    s2, s3 = s * s, s * s * s
    h00, h10, h01 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2
    d00, d10, d01 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, -6 * s2 + 6 * s
    value = h00 * x0 + h10 * span * m0 + h01 * target
    slope = (d00 * x0 + d01 * target) / span + d10 * m0
    return value, slope


#: The mid-swing re-plan modes of :class:`FloatGait` (None: off, the oscillator's own
#: behaviour): "both" re-plans the swing foot to ``+S/4`` and the stance foot to ``-S/4``
#: (what the stride's plan does at a phase start), "swing" the swing foot only.
REPLAN_MODES = (None, "both", "swing")


def coefficients(kind: Kind, v0, operand):
    """``(A, B)`` of one coordinate for one phase (floats)."""
    if kind == Kind.WAVE:
        return v0, operand
    if kind == Kind.RISE:
        return v0, operand - v0
    if kind == Kind.FALL:
        return operand, v0 - operand
    return (v0 + operand) / 2, (v0 - operand) / 2


def end_value(kind: Kind, v0, operand):
    """Where a coordinate stands at the end of the phase."""
    return v0 if kind == Kind.WAVE else operand


def yaw_split(phi: float) -> tuple[float, float]:
    """(phi_L, phi_R) of eq. 17-18 in degrees: the 3:7 split, moving foot first."""
    return (0.3 * phi, -0.7 * phi) if phi >= 0 else (-0.7 * phi, 0.3 * phi)


def rest_pose(p: GaitParams) -> list[float]:
    """Coordinates standing still, in :class:`Coord` order."""
    v = [0.0] * len(Coord)
    v[Coord.LY], v[Coord.RY] = p.hip_y, -p.hip_y
    v[Coord.LZ] = v[Coord.RZ] = -p.height
    return v


# --- the float generator -----------------------------------------------------------------

class GaitSample(NamedTuple):
    """One control tick of the gait: waist and ankle positions (m) and hip yaw (rad)."""
    t: float
    mode: str                 # "start", "gait", "end" or "idle"
    phase: int                # 1..6 (0 when idle)
    stride: int               # 0 = start mode, 1.. gait cycles, then the end mode
    swing: str | None         # "L", "R" or None
    waist: tuple[float, float, float]
    left: tuple[float, float, float, float]
    right: tuple[float, float, float, float]
    stride_boundary: bool     # first tick of a new stride
    phi: float                # phi latched for this stride (deg)


class Sequencer:
    """Modes, phases, stride count, stop request and latching, shared by the models.

    ``advance()`` is called once per tick and returns ``(phase, index, new_phase,
    new_stride)``; ``index`` counts ticks within the phase.  The owner supplies
    ``ticks(phase)``, latches the turning command when ``new_stride`` is true (a gait
    cycle, or the end mode, begins) and the step command (stride and lift) when
    :attr:`new_step` is true: at every step, i.e. at each ``new_stride`` and at the start
    of the cycle's second step (phase 4).
    """

    def __init__(self, ticks_half: int):
        self.ticks_half = ticks_half
        self.phase = 0          # 0 = not started yet / idle after the walk
        self.index = 0
        self.stride = 0
        self.stop_requested = False
        self.done = False
        #: The tick just advanced to starts a step: latch the step command.
        self.new_step = False
        self._started = False
        #: Ticks of the running phase when it was cut short (FloatGait's shortened
        #: re-plan), else None; cleared at the next phase.
        self.cut = None

    def ticks(self, phase: int) -> int:
        return self.ticks_half if PHASES[phase].half else 2 * self.ticks_half

    def phase_ticks(self) -> int:
        """Ticks of the running phase (its cut, if any)."""
        return self.ticks(self.phase) if self.cut is None else self.cut

    def advance(self):
        self.new_step = False
        if self.done:
            return 0, 0, False, False
        if not self._started:
            self._started = True
            self.phase, self.index, self.stride = 1, 0, 0
            self.new_step = True
            return 1, 0, True, True
        self.index += 1
        if self.index < self.phase_ticks():
            return self.phase, self.index, False, False
        self.index = 0
        self.cut = None
        nxt = {1: 2, 3: 4, 5: 6}.get(self.phase)
        if self.phase in (2, 4):
            nxt = 5 if self.stop_requested else 3
        if self.phase == 6:
            self.done, self.phase = True, 0
            return 0, 0, False, False
        new_stride = nxt in (3, 5)
        if new_stride:
            self.stride += 1
        self.new_step = nxt in (3, 4, 5)
        self.phase = nxt
        return nxt, 0, True, new_stride


class FloatGait:
    """Float golden model of the gait, stepped once per control tick.

    Parameters
    ----------
    params : GaitParams
    phi : float
        Turning direction for the first gait cycle (deg of hip yaw).

    replan : {None, "both", "swing"}
        The mid-swing re-plan (an experiment of docs/push-recovery.md, float model only;
        the oscillator core and the bit-true model have no such thing).  None (default):
        :meth:`replan_stride` is refused and the walk is the oscillator's.  Otherwise
        :meth:`replan_stride` changes the running gait step's stride at the next tick: the
        sagittal coordinates ("both": swing and stance foot x; "swing": the swing foot's
        only) leave their current position and velocity on a cubic (:func:`hermite_replan`)
        that reaches the new stride's end value at the phase's end with zero velocity.
        ``replan_stride(length, ticks)`` also cuts the phase short: it ends ``ticks`` ticks
        after the last sample, every coordinate's remaining plan run faster (the support
        exchange brought forward).

    The walk starts with the first :meth:`tick`.  :meth:`set_phi` takes effect at the next
    stride boundary (the first tick of a gait cycle), :meth:`set_stride` at the next step
    (the first tick of either phase of a gait cycle), never mid-swing; :meth:`request_stop` lets the current gait cycle finish, then walks the end
    mode.  After the end mode, :attr:`done` is true and ticks return the rest pose.
    """

    def __init__(self, params: GaitParams, phi: float = 0.0, replan: str | None = None):
        if not isinstance(params, GaitParams):
            raise TypeError(f"params must be a GaitParams, got {type(params).__name__}")
        if replan not in REPLAN_MODES:
            raise ValueError(f"replan must be one of {REPLAN_MODES}, got {replan!r}")
        self.replan = replan
        self._hermite: dict[int, tuple[float, float, float, float]] = {}
        self._replan_req = None
        self._warp = None       # (index, u, du per tick) of a cut phase
        self.params = params
        self._seq = Sequencer(params.ticks_half)
        self._pending_phi = params.check_phi(phi)
        self._pending_stride = (params.stride, params.lift_gait)
        self._phi = 0.0
        self._stride_cmd = self._pending_stride
        self._values = rest_pose(params)
        self._coef = [(v, 0.0, Basis.S_HALF) for v in self._values]
        self._n = 0

    # --- commands ------------------------------------------------------------------------
    def set_phi(self, phi: float) -> None:
        """Turning direction (deg of hip yaw) for the gait cycles from the next boundary."""
        self._pending_phi = self.params.check_phi(phi)

    def set_stride(self, length: float, lift: float) -> None:
        """Stride S^G (m, signed) and lift H^G (m) from the next step: the swing foot of
        that step ends ``length / 4`` ahead of the waist, the stance foot as far behind."""
        self._pending_stride = self.params.check_stride(length, lift)

    def request_stop(self) -> None:
        """Finish the current gait cycle (or the start mode), then walk the end mode."""
        self._seq.stop_requested = True

    def can_replan(self) -> bool:
        """The next tick runs inside a gait step (p3/p4, not its first tick), where
        :meth:`replan_stride` takes effect."""
        seq = self._seq
        return (self.replan is not None and not seq.done and seq.phase in (3, 4)
                and seq.index + 1 < seq.phase_ticks())

    def replan_stride(self, length: float, ticks: int | None = None) -> bool:
        """Re-plan the running gait step to stride ``length`` (m, signed) from the next
        tick on (``replan`` mode only); returns whether it will take effect
        (:meth:`can_replan`; a request at a phase start is dropped: the phase's plan takes
        the stride latched there).  ``ticks`` (>= 2): the phase ends that many ticks after
        the last sample, if that is sooner than its end.  The pending step command is not
        touched."""
        if self.replan is None:
            raise RuntimeError("replan_stride needs FloatGait(..., replan='both' or 'swing')")
        length, _ = self.params.check_stride(length, self.params.lift_gait)
        if ticks is not None and (isinstance(ticks, bool) or not isinstance(ticks, int)
                                  or ticks < 2):
            raise ValueError(f"ticks must be an integer >= 2, got {ticks!r}")
        if not self.can_replan():
            return False
        self._replan_req = (length, ticks)
        return True

    def _u(self, index: int) -> float:
        if self._warp is None:
            return index / self._seq.ticks(self._seq.phase)
        i0, u0, du = self._warp
        return u0 + (index - i0) * du

    def _coord(self, i: int, u: float) -> float:
        h = self._hermite.get(i)
        if h is not None:
            return hermite_replan(*h, u)[0]
        a, b, basis = self._coef[i]
        return a + b * float(eval_basis(basis, u))

    def _apply_replan(self, length: float, phase: int, u0: float, scale: float = 1.0) -> None:
        """``scale``: the old u per tick over the new (a cut phase), so that the sagittal
        coordinates' velocity in time is kept."""
        swing = Coord.LX if phase == 3 else Coord.RX
        stance = Coord.RX if phase == 3 else Coord.LX
        targets = {swing: length / 4}
        if self.replan == "both":
            targets[stance] = -length / 4
        for i, target in targets.items():
            h = self._hermite.get(i)
            if h is not None:
                x0, m0 = hermite_replan(*h, u0)
            else:
                a, b, basis = self._coef[i]
                x0 = a + b * float(eval_basis(basis, u0))
                m0 = b * float(basis_slope(basis, u0))
            self._hermite[i] = (u0, x0, m0 * scale, target)
            self._values[i] = target
        self._stride_cmd = (length, self._stride_cmd[1])

    @property
    def done(self) -> bool:
        return self._seq.done

    def peek(self, u: float) -> tuple[float, ...]:
        """Coordinates (:class:`Coord` order) of the current phase at ``u`` in [0, 1].

        ``peek(1.0)`` after the last tick of a phase is where the phase ends, which the
        first tick of the next phase must equal (continuity checks, fine plots).
        """
        u = check_range("u", u, 0.0, 1.0)
        if self._hermite:
            return tuple(self._coord(i, u) for i in range(len(self._coef)))
        return tuple(a + b * float(eval_basis(basis, u)) for a, b, basis in self._coef)

    # --- stepping ------------------------------------------------------------------------
    def _stride_values(self) -> StrideValues:
        p = self.params
        s, h = self._stride_cmd
        yaw = math.radians(abs(self._phi))
        return StrideValues(s / 4, p.lift_start, h, p.lift_end, p.sway_x, p.sway_y,
                            p.bob_z, 0.3 * yaw, 0.7 * yaw, int(np.sign(self._phi)))

    def tick(self) -> GaitSample:
        seq = self._seq
        phase, index, new_phase, new_stride = seq.advance()
        t = self._n / self.params.tick_rate
        self._n += 1
        if phase == 0:
            v = self._values
            return GaitSample(t, "idle", 0, seq.stride, None, tuple(v[0:3]), tuple(v[3:7]),
                              tuple(v[7:11]), False, self._phi)
        if new_stride:
            self._phi = self._pending_phi
        if seq.new_step:
            self._stride_cmd = self._pending_stride
        if new_phase:
            plan = phase_plan(phase, self._stride_values())
            coef = []
            for i, (kind, basis, operand) in enumerate(plan):
                a, b = coefficients(kind, self._values[i], operand)
                coef.append((a, b, basis))
                self._values[i] = end_value(kind, self._values[i], operand)
            self._coef = coef
            self._hermite = {}
            self._replan_req = None
            self._warp = None
        if self._replan_req is not None:
            # From the last sample on (u of the tick before): position and velocity kept.
            length, cut = self._replan_req
            self._replan_req = None
            last = index - 1
            u0 = self._u(last)
            scale = 1.0
            if cut is not None and last + cut < seq.phase_ticks():
                du_old = self._u(last + 1) - u0
                du = (1.0 - u0) / cut
                self._warp = (last, u0, du)
                seq.cut = last + cut
                scale = du_old / du
            self._apply_replan(length, phase, u0, scale)
        u = self._u(index)
        if self._hermite:
            out = [self._coord(i, u) for i in range(len(self._coef))]
        else:
            out = [a + b * float(eval_basis(basis, u)) for a, b, basis in self._coef]
        info = PHASES[phase]
        # The phi of the stride that is running (the end mode turns nothing new).
        return GaitSample(t, info.mode, phase, seq.stride, info.swing, tuple(out[0:3]),
                          tuple(out[3:7]), tuple(out[7:11]), new_stride, self._phi)


def drive(gait, phis: Sequence[float],
          strides: Sequence[tuple[float, float]] | None = None, on_sample=None) -> list:
    """Walk ``gait`` (a FloatGait or BitTrueGait): start, one gait cycle per phi, end.

    The command for cycle ``k + 1`` is given right after cycle ``k``'s boundary tick (so it
    is pending when the next boundary latches it); the stop is requested the same way after
    the last cycle's boundary.  Returns the samples; ``on_sample(sample)`` sees each one.
    """
    p = gait.params
    phis = [p.check_phi(x) for x in phis]
    if strides is not None:
        strides = [p.check_stride(s, h) for s, h in strides]
        if len(strides) != len(phis):
            raise ValueError(f"strides must have one entry per gait cycle ({len(phis)}), "
                             f"got {len(strides)}")
    if strides:
        gait.set_stride(*strides[0])
    if not phis:
        gait.request_stop()
    rows = []
    while True:
        s = gait.tick()
        if s.phase == 0:
            return rows
        rows.append(s)
        if on_sample is not None:
            on_sample(s)
        if s.stride_boundary and s.mode == "gait":
            k = s.stride  # gait cycle k (1-based) has just latched phis[k-1]
            if k < len(phis):
                gait.set_phi(phis[k])
                if strides:
                    gait.set_stride(*strides[k])
            else:
                gait.request_stop()


def samples_to_arrays(rows: Sequence[GaitSample]) -> dict[str, np.ndarray]:
    """Samples as one numpy array per field (see :func:`trajectory`)."""
    return {
        "t": np.array([r.t for r in rows]),
        "phase": np.array([r.phase for r in rows], dtype=np.int64),
        "stride": np.array([r.stride for r in rows], dtype=np.int64),
        "mode": np.array([r.mode for r in rows]),
        "swing": np.array([r.swing or "" for r in rows]),
        "boundary": np.array([r.stride_boundary for r in rows], dtype=bool),
        "phi": np.array([r.phi for r in rows]),
        "waist": np.array([r.waist for r in rows]).reshape(-1, 3),
        "left": np.array([r.left for r in rows]).reshape(-1, 4),
        "right": np.array([r.right for r in rows]).reshape(-1, 4),
    }


def trajectory(params: GaitParams, phis: Sequence[float],
               strides: Sequence[tuple[float, float]] | None = None) -> dict[str, np.ndarray]:
    """A whole walk of the float model: start, one gait cycle per entry of ``phis``, end.

    Parameters
    ----------
    params : GaitParams
    phis : sequence of float
        Turning direction (deg) of each gait cycle.  ``len(phis)`` may be zero (start mode
        straight into the end mode).
    strides : sequence of (length, lift), optional
        Per gait cycle stride and lift; defaults to ``params.stride, params.lift_gait``.

    Returns
    -------
    dict of numpy arrays, one row per control tick
        ``t`` (s), ``phase`` (1..6), ``stride``, ``mode`` ("start"/"gait"/"end"),
        ``swing`` ("L"/"R"/""), ``boundary`` (bool), ``phi`` (deg), ``waist`` (N, 3),
        ``left`` (N, 4) and ``right`` (N, 4) (x, y, z in m, yaw in rad).
    """
    gait = FloatGait(params, phi=params.check_phi(phis[0]) if len(phis) else 0.0)
    return samples_to_arrays(drive(gait, phis, strides))


def heading_from_yaw(traj: dict[str, np.ndarray]) -> np.ndarray:
    """Body heading (rad) per tick implied by the hip yaw, for a foot that does not slip.

    While a foot stands on the floor its world yaw is fixed, so the body turns by minus
    the change of that foot's hip yaw.  During p1 and p6 both feet stand and no yaw moves.
    """
    heading = np.zeros(len(traj["t"]))
    for k in range(1, len(heading)):
        # The step from tick k-1 to k belongs to the phase of tick k-1.
        swing = traj["swing"][k - 1]
        stance = "right" if swing == "L" else "left"
        d = traj[stance][k, 3] - traj[stance][k - 1, 3]
        heading[k] = heading[k - 1] - d
    return heading


def world_frame(traj: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Where the walk of ``traj`` takes the robot on the floor, for feet that never slip.

    While a foot stands, its world position and yaw are fixed, and the body pose follows:
    heading ``H = Y_foot - yaw_foot`` and origin ``P_foot - R(H) (x, y)_foot``.  When the
    support changes, the new support foot is pinned where it has just landed.  In p1 and
    p6 (both feet down) the left foot is taken as the reference.

    Returns
    -------
    dict of arrays, one row per tick
        ``heading`` (rad), ``body`` (N, 2) (waist rest point), ``com`` (N, 2),
        ``left``, ``right`` (N, 3: x, y, yaw of the foot), and ``footprints``: (M, 4) rows
        ``(x, y, yaw, side)`` with side +1 left / -1 right, one per foot placement
        (both feet at the start, then each landing).
    """
    n = len(traj["t"])
    heading = np.zeros(n)
    body = np.zeros((n, 2))
    feet = {"left": np.zeros((n, 3)), "right": np.zeros((n, 3))}
    anchor = {s: (traj[s][0, 0], traj[s][0, 1], traj[s][0, 3]) for s in feet}
    prints = [(*anchor["left"], 1.0), (*anchor["right"], -1.0)]
    prev_stance = "left"

    def rot(h, x, y):
        c, s = np.cos(h), np.sin(h)
        return c * x - s * y, s * x + c * y

    def pose(k, side):
        """Body heading and origin at tick k with ``side`` standing at its anchor."""
        fx, fy, fyaw = anchor[side]
        a = traj[side][k]
        h = fyaw - a[3]
        dx, dy = rot(h, a[0], a[1])
        return h, (fx - dx, fy - dy)

    for k in range(n):
        swing = traj["swing"][k]
        stance = "right" if swing == "L" else "left"
        if stance != prev_stance:
            # The new support foot has just landed: pin it where the old support puts it
            # at this tick (the boundary sample, where every coordinate is continuous).
            h, (bx, by) = pose(k, prev_stance)
            f = traj[stance][k]
            px, py = rot(h, f[0], f[1])
            anchor[stance] = (bx + px, by + py, h + f[3])
            prints.append((*anchor[stance], 1.0 if stance == "left" else -1.0))
            prev_stance = stance
        h, b = pose(k, stance)
        heading[k] = h
        body[k] = b
        for side in feet:
            f = traj[side][k]
            px, py = rot(h, f[0], f[1])
            feet[side][k] = (b[0] + px, b[1] + py, h + f[3])
    wx, wy = rot(heading, traj["waist"][:, 0], traj["waist"][:, 1])
    com = body + np.stack([wx, wy], axis=1)
    return {"heading": heading, "body": body, "com": com, "left": feet["left"],
            "right": feet["right"], "footprints": np.array(prints)}
