"""``gaitcore ik``: joint angles and servo goal positions of one leg for one ankle target.

Any finite target is solved as the models solve it: ``Lz`` below ``MIN_LZ`` is raised to it and
a target out of reach (however far) moves along its direction onto the reach limit; either
sets ``unreachable`` and prints a note on stderr saying where the ankle goes instead.
"""

from __future__ import annotations

import json
import math
import re
import sys

import numpy as np

from gaitcore.files import atomic_write_json
from gaitcore.golden.ik import MIN_LZ, forward_kinematics, leg_ik
from gaitcore.golden.ik_bittrue import DEFAULT_IK, angle_codes_to_rad, ik_bittrue, quantize_inputs
from gaitcore.golden.shared.geometry import DEFAULT_LEG, JOINTS, SIDES, LegGeometry
from gaitcore.golden.shared.servo import angle_to_goal


def configure(parser):
    # argparse's own test for a negative number knows neither exponents nor inf.
    parser._negative_number_matcher = NEGATIVE_NUMBER
    parser.add_argument("lx", type=float, help="ankle x relative to the hip, forward (m)")
    parser.add_argument("ly", type=float, help="ankle y relative to the hip, left (m)")
    parser.add_argument("lz", type=float,
                        help=f"hip-to-ankle vertical distance, downwards (m); below "
                             f"{MIN_LZ} it saturates there")
    parser.add_argument("--yaw", type=float, default=0.0, help="hip yaw (rad, default 0)")
    parser.add_argument("--side", choices=SIDES, default="L", help="leg (default L)")
    parser.add_argument("--thigh", type=float, default=DEFAULT_LEG.thigh,
                        help=f"thigh length l_t (m, default {DEFAULT_LEG.thigh})")
    parser.add_argument("--calf", type=float, default=DEFAULT_LEG.calf,
                        help=f"calf length l_c (m, default {DEFAULT_LEG.calf})")
    parser.add_argument("--roll", choices=("exact", "paper"), default="exact",
                        help="roll equation: exact geometry or eq. 7 literally (default exact)")
    parser.add_argument("--bittrue", action="store_true",
                        help="also give the bit-true (hardware) result for the default leg")
    parser.add_argument("--json", metavar="FILE", help="also write the result to FILE")


#: What argparse takes for a negative number (so ``gaitcore ik 0.01 -1e-3 -inf`` reads three
#: coordinates, not options): decimals, exponents, inf and nan.
NEGATIVE_NUMBER = re.compile(r"^-((\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|inf|infinity|nan)$",
                             re.IGNORECASE)


def solve(args) -> dict:
    for name in ("lx", "ly", "lz", "yaw", "thigh", "calf"):
        value = getattr(args, name)
        if not math.isfinite(value):
            raise ValueError(f"{name if name in ('lx', 'ly', 'lz') else '--' + name} must be "
                             f"a finite number, got {value}")
    geom = LegGeometry(thigh=args.thigh, calf=args.calf)
    L = np.array([args.lx, args.ly, args.lz])
    angles, unreachable = leg_ik(L, args.yaw, geom, roll=args.roll)
    result = {
        "L_m": L.tolist(), "yaw_rad": args.yaw, "side": args.side, "roll": args.roll,
        "geometry": {"thigh": geom.thigh, "calf": geom.calf},
        "unreachable": bool(unreachable),
        "angles_rad": dict(zip(JOINTS, map(float, angles))),
        "angles_deg": dict(zip(JOINTS, map(lambda a: float(math.degrees(a)), angles))),
        "goals": dict(zip(JOINTS, map(int, angle_to_goal(angles, args.side)))),
        "fk_L_m": forward_kinematics(angles, geom).tolist(),
    }
    if args.bittrue:
        if geom != DEFAULT_IK.geom:
            raise ValueError("--bittrue models the default leg only: leave --thigh and "
                             f"--calf at {DEFAULT_IK.geom.thigh} and {DEFAULT_IK.geom.calf}")
        codes = quantize_inputs(DEFAULT_IK, L, args.yaw)
        bt = ik_bittrue(DEFAULT_IK, *codes, SIDES.index(args.side))
        result["bittrue"] = {
            "input_codes": dict(zip(("lx", "ly", "lz", "yaw"), (int(c) for c in codes))),
            # The target the core solves: beyond its +-0.5 m input, L saturated radially.
            "L_m": DEFAULT_IK.length.to_float(np.array(codes[:3])).tolist(),
            "unreachable": bool(bt["unreachable"][0]),
            "angle_codes": dict(zip(JOINTS, map(int, bt["angles"][0]))),
            "angles_deg": dict(zip(JOINTS, map(float, np.degrees(
                angle_codes_to_rad(DEFAULT_IK, bt["angles"][0]))))),
            "goals": dict(zip(JOINTS, map(int, bt["goals"][0]))),
        }
    return result


def run(args) -> int:
    result = solve(args)
    if args.json:
        atomic_write_json(args.json, result)
    print(json.dumps(result, indent=2))
    if result["unreachable"]:
        fk = ", ".join(f"{v:.6g}" for v in result["fk_L_m"])
        print(f"gaitcore ik: note: target saturated (unreachable): Lz below {MIN_LZ} m is "
              f"raised to it, a target out of reach moves along its direction onto the reach "
              f"limit; the ankle goes to ({fk}) m", file=sys.stderr)
    return 0
