"""The hexapod's geometry, leg numbering and joint conventions (paper 003, Sect. 2, Table 11).

One set of numbers for the models (:mod:`.ik`, :mod:`.gait`) and the MuJoCo robot
(:mod:`gaitcore.sim.hexapod.robot`), SI units.  Body frame: origin at the body centre in
the plane of the coxa joints, +x forward, +y left, +z up.

Legs (Fig. 1, Table 5): the right side holds legs 1, 2, 3 from front to back, the left side
legs 4, 5, 6, also from front to back (the paper leaves the left side's order open; the
tripods 1-3-5 and 2-4-6 are the same either way).  Every leg is mounted square to the body
(the paper's Fig. 2 model, legs in planes normal to the direction of motion), its coxa joint
at ``(x_j, +-body_half_width, 0)``.

Leg frame of leg j: origin at its coxa joint, +x pointing out of the body along the mount
direction (``mount_yaw``: -pi/2 for the right legs, +pi/2 for the left), +z up,
+y = z x x (forward for the right legs, backward for the left).  Zero pose: the leg straight
out along +x.  Every leg has the same axes (mirroring is only in the mount):

=======  ==============================  ==========================================
joint    axis                            positive angle
=======  ==============================  ==========================================
coxa     +z of the leg frame             the leg swings towards +y (counterclockwise
                                         seen from above)
femur    -y of the coxa-turned frame     the femur rises (knee up)
tibia    +y of the coxa-turned frame     the tibia bends down, away from the femur's
                                         line (0: tibia in line with the femur)
=======  ==============================  ==========================================

The coxa link lies along x from the coxa joint to the femur joint (both at z = 0); the femur
and tibia pitch axes are parallel.  The foot is a sphere whose centre is the end of the tibia
(the point the IK places); it touches the ground ``foot_radius`` below that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["LEGS", "RIGHT_LEGS", "LEFT_LEGS", "LEG_JOINT_KINDS", "HexapodGeometry", "check_leg",
           "DEFAULT_HEXAPOD"]

#: Leg numbers as the paper has them (Fig. 1).
LEGS = (1, 2, 3, 4, 5, 6)
#: Right side, front to back; left side, front to back.
RIGHT_LEGS = (1, 2, 3)
LEFT_LEGS = (4, 5, 6)
#: One leg's joints, body to foot, in the order the IK returns its angles.
LEG_JOINT_KINDS = ("coxa", "femur", "tibia")


def _length(name: str, v, lo: float, hi: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
            or not lo <= v <= hi:
        raise ValueError(f"HexapodGeometry.{name} must be a length in [{lo}, {hi}] m, "
                         f"got {v!r}")
    return float(v)


@dataclass(frozen=True)
class HexapodGeometry:
    """Dimensions of the hexapod (m).

    Parameters
    ----------
    coxa, femur, tibia : float
        Link lengths L_c, L_f, L_t of Table 11 (0.05, 0.1, 0.2): coxa joint to femur joint,
        femur joint to tibia joint, tibia joint to the foot centre.
    body_half_width : float
        Lateral offset of every coxa joint from the body centre line (our choice: 0.15, so
        that the feet stand ``S_P / 2 = 0.3`` m out, Table 11 read as the distance between
        the left and right foot tracks).
    leg_spacing : float
        Distance along the body between adjacent coxa joints (our choice; the paper gives
        none): front legs at ``+leg_spacing``, middle at 0, rear at ``-leg_spacing``.
    stance_reach : float
        Neutral horizontal distance of the foot centre from its coxa joint, along the leg
        frame's +x (``S_P / 2 - body_half_width``).
    body_height : float
        Height of the coxa joints' plane above the floor when standing (the paper's H_B; its
        0.4 m is out of reach of 0.35 m of leg, docs/hexapod.md).
    foot_radius : float
        Radius of the foot sphere.
    """

    coxa: float = 0.05
    femur: float = 0.1
    tibia: float = 0.2
    body_half_width: float = 0.15
    leg_spacing: float = 0.2
    stance_reach: float = 0.15
    body_height: float = 0.2
    foot_radius: float = 0.015

    def __post_init__(self):
        for name in ("coxa", "femur", "tibia", "foot_radius"):
            _length(name, getattr(self, name), 1e-3, 1.0)
        _length("body_half_width", self.body_half_width, 0.01, 1.0)
        _length("leg_spacing", self.leg_spacing, 0.01, 1.0)
        _length("stance_reach", self.stance_reach, 0.0, 2.0)
        _length("body_height", self.body_height, 0.0, 2.0)
        r = math.hypot(self.stance_reach - self.coxa, self.stand_depth)
        if not (self.min_reach < r < self.reach):
            raise ValueError(
                f"HexapodGeometry: the standing foot (stance_reach {self.stance_reach} m, "
                f"body_height {self.body_height} m) lies {r:.4g} m from the femur joint; "
                f"the femur and tibia reach only ({self.min_reach:.4g}, {self.reach:.4g}) m")

    @property
    def reach(self) -> float:
        """Longest femur-joint-to-foot distance (femur and tibia in line), L_f + L_t."""
        return self.femur + self.tibia

    @property
    def min_reach(self) -> float:
        """Shortest femur-joint-to-foot distance (tibia folded onto the femur)."""
        return abs(self.tibia - self.femur)

    @property
    def stand_depth(self) -> float:
        """Depth of the standing foot centre below the coxa plane: ``body_height -
        foot_radius``."""
        return self.body_height - self.foot_radius

    @property
    def track_width(self) -> float:
        """Distance between the left and right feet when standing (the paper's S_P)."""
        return 2.0 * (self.body_half_width + self.stance_reach)

    def side(self, leg: int) -> str:
        """``"right"`` for legs 1-3, ``"left"`` for 4-6."""
        return "right" if check_leg(leg) in RIGHT_LEGS else "left"

    def mount(self, leg: int) -> tuple[float, float, float]:
        """``(x, y, mount_yaw)`` of the leg's coxa joint in the body frame."""
        leg = check_leg(leg)
        row = (RIGHT_LEGS if leg in RIGHT_LEGS else LEFT_LEGS).index(leg)
        x = (1 - row) * self.leg_spacing
        if leg in RIGHT_LEGS:
            return x, -self.body_half_width, -math.pi / 2
        return x, self.body_half_width, math.pi / 2

    def neutral_foot(self, leg: int) -> tuple[float, float, float]:
        """Standing foot centre in the leg frame: ``(stance_reach, 0, -stand_depth)``."""
        check_leg(leg)
        return self.stance_reach, 0.0, -self.stand_depth


def check_leg(leg) -> int:
    """``leg`` if it is one of :data:`LEGS`, else a ValueError naming it."""
    if isinstance(leg, bool) or leg not in LEGS:
        raise ValueError(f"leg must be one of {LEGS} (Fig. 1 numbering), got {leg!r}")
    return int(leg)


#: The robot we simulate: Table 11's links, our body and standing height.
DEFAULT_HEXAPOD = HexapodGeometry()
