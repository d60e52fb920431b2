"""Packing a stream payload's field values into its bits and back, from its layout.

Every bench that talks to a core's Verilog (the stream harness, the oscillator and learner
benches, the closed loop's cocotb bus) packs and unpacks payloads with
:class:`PayloadCodec`, built from the component's signature, never by hand per core.
"""

from __future__ import annotations

from amaranth.lib import data

from gaitcore.cosim.rtl.verilog import payload_fields

__all__ = ["PayloadCodec", "as_lists", "as_index_dicts"]


def as_lists(v):
    """Nested dicts whose keys are array indices ("0", "1", ...) as lists (an unpacked
    payload as the closed loop's ports use it)."""
    if isinstance(v, dict):
        if v and all(isinstance(k, str) and k.isdigit() for k in v):
            return [as_lists(v[str(i)]) for i in range(len(v))]
        return {k: as_lists(x) for k, x in v.items()}
    return v


def as_index_dicts(v):
    """Lists as dicts keyed by index strings, as :meth:`PayloadCodec.pack` expects."""
    if isinstance(v, (list, tuple)):
        return {str(i): as_index_dicts(x) for i, x in enumerate(v)}
    if isinstance(v, dict):
        return {k: as_index_dicts(x) for k, x in v.items()}
    return v


class PayloadCodec:
    """Packs field values into a payload's bits and back, from its layout.

    Parameters
    ----------
    fields : list of dict
        Leaf fields: ``path`` (tuple of names; nested layouts give longer paths),
        ``offset``, ``width``, ``signed``.  Build it with :meth:`from_layout`.
    width : int
        Payload width in bits.
    """

    def __init__(self, fields: list[dict], width: int):
        self.fields = [dict(f, path=tuple(f["path"])) for f in fields]
        self.width = width

    @classmethod
    def from_layout(cls, layout) -> PayloadCodec:
        layout = data.Layout.cast(layout)
        return cls(payload_fields(layout), layout.size)

    def to_json(self) -> dict:
        return {"fields": [dict(f, path=list(f["path"])) for f in self.fields],
                "width": self.width}

    @classmethod
    def from_json(cls, obj: dict) -> PayloadCodec:
        return cls(obj["fields"], obj["width"])

    @staticmethod
    def _get(values: dict, path: tuple, what: str):
        v = values
        for p in path:
            if not isinstance(v, dict) or p not in v:
                raise ValueError(f"{what}: missing field {'.'.join(path)} (got {values!r})")
            v = v[p]
        return v

    def pack(self, values: dict, what: str = "payload") -> int:
        """Bits of a payload given as a (nested) dict of integer field values.

        Raises ``ValueError`` naming ``what`` and the field if a value is missing or does
        not fit its field (stimulus is never silently wrapped).
        """
        bits = 0
        for f in self.fields:
            v = self._get(values, f["path"], what)
            try:
                v = int(v)
            except (TypeError, ValueError):
                raise ValueError(f"{what}: field {'.'.join(f['path'])} must be an integer, "
                                 f"got {v!r}") from None
            lo, hi = ((-(1 << (f["width"] - 1)), (1 << (f["width"] - 1)) - 1) if f["signed"]
                      else (0, (1 << f["width"]) - 1))
            if not lo <= v <= hi:
                raise ValueError(f"{what}: field {'.'.join(f['path'])} = {v} does not fit "
                                 f"[{lo}, {hi}] ({'s' if f['signed'] else 'u'}{f['width']})")
            bits |= (v & ((1 << f["width"]) - 1)) << f["offset"]
        return bits

    def unpack(self, bits: int) -> dict:
        """(Nested) dict of field values from payload bits; signed fields sign-extended."""
        out: dict = {}
        for f in self.fields:
            v = (bits >> f["offset"]) & ((1 << f["width"]) - 1)
            if f["signed"] and v >> (f["width"] - 1):
                v -= 1 << f["width"]
            d = out
            for p in f["path"][:-1]:
                d = d.setdefault(p, {})
            d[f["path"][-1]] = v
        return out

    def diff(self, got: dict, expected: dict) -> list[str]:
        """One line per field where ``got`` and ``expected`` differ."""
        lines = []
        for f in self.fields:
            name = ".".join(f["path"])
            g = self._get(got, f["path"], "output")
            e = self._get(expected, f["path"], "expected")
            if int(g) != int(e):
                mask = (1 << f["width"]) - 1
                lines.append(f"{name} = {g} (0x{g & mask:x}), expected {e} (0x{e & mask:x})")
        return lines
