"""The oscillator's own reading of Table 3 against the models'.

The hardware writes its phase plan and rest pose out as tables
(:data:`gaitcore.hdl.oscillator.PHASE_PLAN`, :data:`~gaitcore.hdl.oscillator.REST_POSE`);
the float and bit-true models compute theirs with :func:`gaitcore.golden.gait.phase_plan`
and :func:`gaitcore.golden.gait_bittrue.rest_codes`.  Here the model's functions run on
symbolic operands, which record which register an operand comes from and its sign, and the
result must equal the hardware's table entry by entry: two independent readings that
agree, where the bit-for-bit walks could not see a slip both sides share.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from gaitcore.golden.gait import PHASES, Basis, Coord, Kind, StrideValues, phase_plan
from gaitcore.golden.gait_bittrue import ParamCodes, rest_codes
from gaitcore.hdl.oscillator import (
    PHASE_FIELDS, PHASE_PLAN, PHI_SIGN_CODES, PLAN_SOURCES, REST_POSE, PlanEntry)


@dataclass(frozen=True)
class Operand:
    """A symbolic operand: the register it comes from (None: zero) and its sign.

    The plan and the rest pose use only unary minus and a product with 0 (their zero), so
    evaluating them on these yields each coordinate's source and sign.
    """
    source: str | None
    negate: bool = False

    def __neg__(self):
        return Operand(self.source, not self.negate) if self.source else self

    def __mul__(self, other):
        if other != 0:
            raise TypeError("the plan may scale an operand only by 0")
        return Operand(None)

    __rmul__ = __mul__


def symbolic(value) -> Operand:
    if isinstance(value, Operand):
        return value
    if value == 0:
        return Operand(None)
    raise TypeError(f"operand {value!r} is not a register, its negation or 0")


def model_plan(phase: int, sign: int) -> list[PlanEntry]:
    ops = StrideValues(**{f: Operand(f) for f in PLAN_SOURCES}, phi_sign=sign)
    entries = []
    for kind, basis, operand in phase_plan(phase, ops):
        opd = symbolic(operand)
        entries.append(PlanEntry(Kind(kind), Basis(basis), opd.source, opd.negate))
    return entries


def test_sources_are_the_models_operands():
    assert set(PLAN_SOURCES) == set(StrideValues._fields) - {"phi_sign"}
    assert len(PLAN_SOURCES) == len(set(PLAN_SOURCES))
    assert sorted(PHI_SIGN_CODES.values()) == [-1, 0, 1]


def test_plan_covers_every_phase_and_sign():
    assert set(PHASE_PLAN) == {(ph, code) for ph in PHASES for code in PHI_SIGN_CODES}
    for row in PHASE_PLAN.values():
        assert len(row) == len(Coord)
        for e in row:
            assert isinstance(e.kind, Kind) and isinstance(e.basis, Basis)
            assert e.source in PLAN_SOURCES or (e.source is None and not e.negate)


@pytest.mark.parametrize("code", sorted(PHI_SIGN_CODES))
@pytest.mark.parametrize("phase", sorted(PHASES))
def test_hardware_plan_equals_model_plan(phase, code):
    model = model_plan(phase, PHI_SIGN_CODES[code])
    hw = PHASE_PLAN[phase, code]
    wrong = [f"{c.name}: hardware {hw[c]}, model {model[c]}"
             for c in Coord if hw[c] != model[c]]
    assert not wrong, f"phase {phase}, phi sign {PHI_SIGN_CODES[code]:+d}: " + "; ".join(wrong)


def test_hardware_rest_pose_equals_model_rest_pose():
    model = [symbolic(v) for v in
             rest_codes(ParamCodes(*(Operand(f) for f in ParamCodes._fields)))]
    assert len(REST_POSE) == len(Coord)
    for c in Coord:
        source, negate = REST_POSE[c]
        assert (source, negate) == (model[c].source, model[c].negate), c.name


def test_symbolic_operands_refuse_other_arithmetic():
    """The trick sees only negation and zeroing: anything else in the model must fail
    here loudly rather than compare as a wrong entry."""
    with pytest.raises(TypeError):
        Operand("quarter") * 2
    with pytest.raises(TypeError):
        symbolic(3)


def test_hardware_phase_fields_equal_the_models_phases():
    """The sample's mode and swing per phase, read by the hardware on its own."""
    assert set(PHASE_FIELDS) == set(PHASES)
    for ph, info in PHASES.items():
        assert PHASE_FIELDS[ph] == (info.mode, info.swing), ph
