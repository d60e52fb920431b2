"""Navigation level core (paper 003, Sect. 4.3): the robot's y and heading to the step
command and the six legs' strokes.

Computes, bit for bit, :func:`gaitcore.golden.hexapod.navigation_bittrue.
nav_command_bittrue` followed by :func:`~gaitcore.golden.hexapod.navigation_bittrue.
foot_strokes_bittrue` (read that module for the law), in a fixed order on one iterative
:class:`~gaitcore.hdl.cordic.Cordic` (ROTATE: eq. 11's ``T_g(theta)^T`` on the step) and
one signed :class:`~gaitcore.hdl.hexapod.multiplier.TiledMultiplier`:

1. ``E_y = saturate(-y)``, ``E_theta = -theta`` (the binary angle wraps);
2. ``turn = clamp(round(k_turn E_theta))``; ``length = lambda - round(|turn| r_max)``;
   ``phi = clamp(round(k_phi E_y))``: three products;
3. ``(forward, lateral)``: the CORDIC's rotation of ``(length, 0)`` by ``phi + E_theta``;
4. ``turn`` times each distinct foot coordinate (four products for the default feet:
   ``x`` = +-0.2 m, ``y`` = +-0.3 m; a zero coordinate needs none), then the strokes
   ``(forward - turn y_j, lateral + turn x_j)``, saturated.

Every input word has a defined result: ``y`` = the format's most negative code saturates
``E_y``, any heading is an angle.  Once an iteration (0.25 s) time is no constraint:
:attr:`Navigation.latency` is 108 clocks.
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal, signed
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.cordic import DEFAULT_CONFIG as NAV_CORDIC
from gaitcore.golden.cordic import Mode
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT
from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.golden.hexapod.navigation import DEFAULT_NAVIGATION
from gaitcore.golden.hexapod.navigation_bittrue import (ANGLE, CORDIC_SHIFT, K_FRAC, NAV_STEP,
                                                        NAV_TURN, NAV_Y, NavConstants)

from ..cordic import Cordic
from ..fixed import round_shift, saturate, shape
from .multiplier import ProductStep, TiledMultiplier, product_clocks

__all__ = ["Navigation", "input_layout", "output_layout", "stroke_layout", "rotate_and_hold",
           "default_core"]

#: The engine's modes: ROTATE is used; VECTOR beside it keeps the mode register from
#: being a constant (see LegIKConfig.cordic_modes).
_MODES = (Mode.ROTATE, Mode.VECTOR)


def stroke_layout() -> data.StructLayout:
    """One leg's stroke vector (body frame), ``hexnav_step``."""
    return data.StructLayout({"x": shape(NAV_STEP), "y": shape(NAV_STEP)})


def input_layout() -> data.StructLayout:
    return data.StructLayout({"y": shape(NAV_Y), "theta": shape(ANGLE)})


def output_layout() -> data.StructLayout:
    return data.StructLayout({
        "forward": shape(NAV_STEP), "lateral": shape(NAV_STEP), "turn": shape(NAV_TURN),
        "strokes": data.ArrayLayout(stroke_layout(), len(LEGS)),
    })


def _clamp(value, limit: int):
    return Mux(value > limit, limit, Mux(value < -limit, -limit, value))


class Navigation(wiring.Component):
    """The navigation law: one step command and six strokes per pose.

    Parameters
    ----------
    const : NavConstants
        The law's constants (:meth:`NavConstants.of`); the step ``lambda`` and the turn's
        cost must keep ``length`` inside the CORDIC's input (+-0.25 m).

    Members
    -------
    i : In(stream.Signature(StructLayout{y, theta}))
        The robot's lateral offset from the path (``hexnav_y``) and heading (``angle24``).
    o : Out(stream.Signature(StructLayout{forward, lateral, turn, strokes[6]{x, y}}))
        The step command (``hexnav_step``, ``hexnav_turn``) and the legs' strokes
        (``hexnav_step``, body frame), in input order.

    Attributes
    ----------
    latency : int
        Clocks from taking a pose to its result: 108 by default.
    interval : int
        Clocks between taken poses with the output always ready: ``latency + 1``.
    """

    def __init__(self, const: NavConstants):
        if not isinstance(const, NavConstants):
            raise TypeError(f"const must be a NavConstants, got {const!r}")
        din = NAV_CORDIC.data_in
        lo, hi = din.min_int >> CORDIC_SHIFT, din.max_int >> CORDIC_SHIFT
        # The largest turn's cost, rounded half up as the law rounds it.
        cost = (const.turn_max * const.r_max + (1 << (NAV_Y.frac_bits - 1))) >> NAV_Y.frac_bits
        shortest = const.stroke - cost
        if not (const.stroke <= hi and shortest >= lo):
            raise ValueError(f"const: the step length must stay in [{lo}, {hi}] hexnav_step "
                             f"codes (the CORDIC input), got stroke {const.stroke} and at "
                             f"most {const.stroke - shortest} of it for the turn")
        self._const = const
        super().__init__({"i": In(stream.Signature(input_layout())),
                          "o": Out(stream.Signature(output_layout()))})

    @property
    def const(self) -> NavConstants:
        return self._const

    @property
    def foot_codes(self) -> tuple:
        """The distinct non-zero foot coordinates, in the order their products are made."""
        return tuple(sorted({c for foot in self._const.feet for c in foot if c}))

    @property
    def mul_width(self) -> int:
        c = self._const
        consts = (c.k_turn, c.k_phi, c.r_max, *self.foot_codes)
        return max(ANGLE.width, NAV_Y.width, NAV_TURN.width,
                   *(abs(v).bit_length() + 1 for v in consts))

    @property
    def latency(self) -> int:
        product = product_clocks(self.mul_width, signed=True)
        return 2 + (3 + len(self.foot_codes)) * product + NAV_CORDIC.latency("iterative") + 2

    @property
    def interval(self) -> int:
        """Clocks between taken poses with the output always ready."""
        return self.latency + 1

    def port_docs(self) -> dict:
        docs = {
            "i.payload.y": {"format": NAV_Y, "unit": "m",
                            "meaning": "the robot's lateral offset from the path"},
            "i.payload.theta": {"format": ANGLE, "unit": "pi rad",
                                "meaning": "the robot's heading (binary angle)"},
            "o.payload.forward": {"format": NAV_STEP, "unit": "m",
                                  "meaning": "step command: translation along the body's +x"},
            "o.payload.lateral": {"format": NAV_STEP, "unit": "m",
                                  "meaning": "step command: translation along the body's +y"},
            "o.payload.turn": {"format": NAV_TURN, "unit": "rad",
                               "meaning": "step command: turn about +z per stance"},
        }
        for j in range(len(LEGS)):
            for a in "xy":
                docs[f"o.payload.strokes.{j}.{a}"] = {
                    "format": NAV_STEP, "unit": "m",
                    "meaning": f"leg {j + 1}'s stroke vector, body {a}"}
        return docs

    def elaborate(self, platform):
        m = Module()
        m.submodules.cordic = cordic = Cordic(NAV_CORDIC, arch="iterative", modes=_MODES)
        m.submodules.mul = mul = TiledMultiplier(self.mul_width, signed=True)
        prod = ProductStep(m, mul)
        w = self._words()
        rotate_and_hold(m, cordic, w["cx"], w, self.o)
        with m.FSM():
            self._law(m, w, prod)
            self._rotation(m, w, cordic)
            self._strokes(m, w, prod)
        return m

    def _words(self) -> dict:
        step = shape(NAV_STEP)
        return {
            "e_y": Signal(shape(NAV_Y), name="e_y"),
            "e_th": Signal(shape(ANGLE), name="e_th"),
            "turn": Signal(shape(NAV_TURN), name="turn"),
            "length": Signal(step, name="length"),
            "cx": Signal(shape(NAV_CORDIC.data_in), name="cx"),
            "phi": Signal(shape(ANGLE), name="phi"),
            "cz": Signal(shape(ANGLE), name="cz"),
            "forward": Signal(step, name="forward"),
            "lateral": Signal(step, name="lateral"),
            "rs": {c: Signal(signed(NAV_TURN.width + 1), name=f"turn_foot{k}")
                   for k, c in enumerate(self.foot_codes)},
            "out": Signal(output_layout(), name="out"),
            "full": Signal(name="full"),
        }

    def _law(self, m, w, prod):
        """Steps 1 and 2: the errors, the turn, the step's length and its direction."""
        c = self._const
        with m.State("IDLE"):
            m.d.comb += self.i.ready.eq(~w["full"])
            with m.If(self.i.valid & ~w["full"]):
                m.d.sync += [w["e_y"].eq(saturate(-self.i.payload.y, NAV_Y)),
                             w["e_th"].eq((-self.i.payload.theta)[:ANGLE.width].as_signed())]
                m.next = "TURN"
        prod.states("TURN", w["e_th"], c.k_turn, K_FRAC,
                    lambda p: [w["turn"].eq(_clamp(p, c.turn_max))], "LENGTH")
        magnitude = Mux(w["turn"] < 0, -w["turn"], w["turn"])
        prod.states("LENGTH", magnitude, c.r_max, NAV_Y.frac_bits,
                    lambda p: [w["length"].eq(c.stroke - p)], "PHI")
        prod.states("PHI", w["e_y"], c.k_phi, K_FRAC,
                    lambda p: [w["phi"].eq(_clamp(p, c.approach_max))], "ANGLE")
        with m.State("ANGLE"):
            m.d.sync += [w["cz"].eq((w["phi"] + w["e_th"])[:ANGLE.width].as_signed()),
                         w["cx"].eq(w["length"] << CORDIC_SHIFT)]
            m.next = "ROTATE"

    def _rotation(self, m, w, cordic):
        """Step 3: eq. 11 on the CORDIC."""
        first = "FOOT_0" if self.foot_codes else "OUT"
        with m.State("ROTATE"):
            m.d.comb += cordic.i.valid.eq(1)
            with m.If(cordic.i.ready):
                m.next = "ROTATE_WAIT"
        with m.State("ROTATE_WAIT"):
            with m.If(cordic.o.valid):
                m.d.sync += [w["forward"].eq(round_shift(cordic.o.payload.x, CORDIC_SHIFT)),
                             w["lateral"].eq(round_shift(cordic.o.payload.y, CORDIC_SHIFT))]
                m.next = first

    def _strokes(self, m, w, prod):
        """Step 4: the turn's products and the strokes into the output register."""
        c = self._const
        f = NAV_Y.frac_bits + NAV_TURN.frac_bits - NAV_STEP.frac_bits
        codes = self.foot_codes
        for k, code in enumerate(codes):
            then = f"FOOT_{k + 1}" if k + 1 < len(codes) else "OUT"
            prod.states(f"FOOT_{k}", w["turn"], code, f,
                        lambda p, code=code: [w["rs"][code].eq(p)], then)
        out = w["out"]
        with m.State("OUT"):
            m.d.sync += [out.forward.eq(w["forward"]), out.lateral.eq(w["lateral"]),
                         out.turn.eq(w["turn"]), w["full"].eq(1)]
            for j, (xj, yj) in enumerate(c.feet):
                ty = w["rs"][yj] if yj else 0
                tx = w["rs"][xj] if xj else 0
                m.d.sync += [out.strokes[j].x.eq(saturate(w["forward"] - ty, NAV_STEP)),
                             out.strokes[j].y.eq(saturate(w["lateral"] + tx, NAV_STEP))]
            m.next = "IDLE"


def default_core() -> Navigation:
    """The default law (NavigationParams' defaults, Table 11's gait), as ``gaitcore
    verilog`` emits it."""
    return Navigation(NavConstants.of(DEFAULT_GAIT, DEFAULT_NAVIGATION))


def rotate_and_hold(m: Module, cordic, x, w: dict, o) -> None:
    """The wiring the navigation and gait cores share: the iterative CORDIC rotates
    ``(x, 0)`` by ``w["cz"]`` (its answer always taken), and the core's answer
    ``w["out"]`` stands on the stream ``o`` while ``w["full"]``, cleared when taken."""
    m.d.comb += [
        cordic.i.payload.mode.eq(int(Mode.ROTATE)),
        cordic.i.payload.x.eq(x), cordic.i.payload.y.eq(0),
        cordic.i.payload.z.eq(w["cz"]),
        cordic.o.ready.eq(1),
        o.valid.eq(w["full"]),
        o.payload.eq(w["out"]),
    ]
    with m.If(o.valid & o.ready):
        m.d.sync += w["full"].eq(0)
