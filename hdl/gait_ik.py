"""The glue between the oscillator and the leg IK, shared by the controller tops.

:func:`leg_target` and :func:`yaw_to_angle` turn an oscillator sample into one leg's IK
input, in registered stages that run freely from ``(sample, side)`` (bit for bit
:func:`gaitcore.golden.controller.gait_to_ik_codes`); :func:`osc_cfg_gate` passes the
oscillator's register image on only when a controller can run it (the external tick,
``tick_div = 0``, and phases of at least ``OSC_MIN_TICKS_HALF`` ticks).  Used by
:mod:`gaitcore.hdl.controller` (paper 000's straight walk) and
:mod:`gaitcore.hdl.push.controller` (paper 002's push recovery).
"""

from __future__ import annotations

from amaranth.hdl import Array, Const, Mux, Signal, signed

from gaitcore.golden.controller import OSC_MIN_TICKS_HALF, YAW_TO_ANGLE, YAW_TO_ANGLE_FMT
from gaitcore.golden.gait_bittrue import POS, YAW
from gaitcore.golden.shared.geometry import DEFAULT_LEG

from .fixed import saturate, shape

__all__ = ["leg_target", "yaw_to_angle", "osc_cfg_gate"]


def leg_target(m, sample, side, ik_cfg):
    """The ``side`` leg's ankle relative to its hip, in the IK's length format (three
    registered stages), and its yaw (one).  Returns (lx, ly, lz, yaw)."""
    hip = POS.to_int(DEFAULT_LEG.hip_spacing / 2)
    shift = ik_cfg.length.frac_bits - POS.frac_bits
    foot = [sample.left, sample.right]
    w = sample.waist
    fx = Signal(shape(POS))
    fy = Signal(shape(POS))
    fz = Signal(shape(POS))
    fyaw = Signal(shape(YAW))
    hy = Signal(signed(POS.width))
    m.d.sync += [
        fx.eq(Mux(side, foot[1].x, foot[0].x)), fy.eq(Mux(side, foot[1].y, foot[0].y)),
        fz.eq(Mux(side, foot[1].z, foot[0].z)),
        fyaw.eq(Mux(side, foot[1].yaw, foot[0].yaw)),
        hy.eq(Mux(side, -hip, hip)),
    ]
    dx = Signal(signed(POS.width + 1))
    dy = Signal(signed(POS.width + 2))
    dz = Signal(signed(POS.width + 1))
    m.d.sync += [dx.eq(fx - w.x), dy.eq(fy - w.y - hy), dz.eq(w.z - fz)]
    lx = Signal(shape(ik_cfg.length))
    ly = Signal(shape(ik_cfg.length))
    lz = Signal(shape(ik_cfg.length))
    m.d.sync += [lx.eq(saturate(dx << shift, ik_cfg.length)),
                 ly.eq(saturate(dy << shift, ik_cfg.length)),
                 lz.eq(saturate(dz << shift, ik_cfg.length))]
    return lx, ly, lz, fyaw


def yaw_to_angle(m, fyaw, ik_cfg):
    """``fyaw`` times YAW_TO_ANGLE, bit-serial: shift-and-add, one multiplier bit a clock
    (Horner: acc = 2 acc + bit * yaw, the rounding half as the carry in at its bit),
    modulo 2**(frac + angle width): the binary angle wraps, so only those bits matter.

    ``prep`` counts the clocks since sample or side last changed (the caller sets it to
    0 then); the product, and every stage of :func:`leg_target`, has settled at
    ``prep_done``.  Returns (yaw, prep, prep_done).
    """
    frac = YAW_TO_ANGLE_FMT.frac_bits
    steps = max(YAW_TO_ANGLE.bit_length(), frac)
    acc = Signal(frac + ik_cfg.angle.width, name="yaw_acc")
    prep_done = max(3, steps + 1)
    prep = Signal(range(prep_done + 1))
    with m.If(prep != prep_done):
        m.d.sync += prep.eq(prep + 1)
    # Step k (prep = k + 1) takes multiplier bit steps - 1 - k; the carry in adds
    # 2**(frac - 1) once every later doubling is counted.
    bit_rom = Array(Const((YAW_TO_ANGLE >> (steps - p)) & 1 if 1 <= p <= steps else 0, 1)
                    for p in range(prep_done + 1))
    cin_rom = Array(Const(int(frac > 0 and steps - p == frac - 1), 1)
                    for p in range(prep_done + 1))
    with m.If(prep == 0):
        m.d.sync += acc.eq(0)
    with m.Elif(prep <= steps):
        addend = Mux(bit_rom[prep], fyaw, 0)
        m.d.sync += acc.eq((acc << 1) + addend + cin_rom[prep])
    yaw = Signal(shape(ik_cfg.angle))
    m.d.comb += yaw.eq(acc[frac:])
    return yaw, prep, prep_done


def osc_cfg_gate(m, osc, port, ticks_half: int | None = None):
    """``port`` (an ``osc_cfg`` sink) to the oscillator's ``cfg``, an image the controller
    cannot run (too short a phase for its step counter, the oscillator's own tick divider,
    or, when ``ticks_half`` is given, a phase of another length than the one a controller's
    ROMs are built for) consumed at once instead.  Returns the comb "image good" signal."""
    ok = Signal(name="osc_cfg_ok")
    length_ok = (port.payload.ticks_half >= OSC_MIN_TICKS_HALF if ticks_half is None
                 else port.payload.ticks_half == ticks_half)
    m.d.comb += [
        ok.eq(length_ok & (port.payload.tick_div == 0)),
        osc.cfg.payload.eq(port.payload),
        osc.cfg.valid.eq(port.valid & ok),
        port.ready.eq(Mux(ok, osc.cfg.ready, 1)),
    ]
    return ok
