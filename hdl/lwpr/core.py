"""The LWPR core: the command stream, the sequencer over the fields, the final division.

The sequencer runs :func:`gaitcore.hdl.lwpr.program.command`'s order: the prologue, then
per field the kernel and, for a field taking part, its share of the prediction; the
weighted mean by the divider (0 with no field taking part); the result offered on ``o``;
for an update then every field taking part updated, and the new field made (or the
input refused and counted).
"""

from __future__ import annotations

from amaranth.hdl import Cat, Module, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.fixedpoint import ceil_log2
from gaitcore.golden.isqrt import IsqrtConfig
from gaitcore.golden.lwpr import LwprConfig
from gaitcore.golden.lwpr_bittrue import ACC_DEN, ACC_NUM, MAX_FIELDS, X, Y, divide_clocks

from ..divider import Divider
from ..fixed import shape
from .datapath import SQRT_WIDTH, Datapath
from .program import DIVISIONS, STORE_STAGE, Op, Program

__all__ = ["Lwpr", "OP_PREDICT", "OP_UPDATE", "REFUSED_WIDTH", "dump_members", "dump_docs"]

OP_PREDICT = 0
OP_UPDATE = 1
#: The refusal counter's width (it saturates).
REFUSED_WIDTH = 32


class Lwpr(wiring.Component):
    """LWPR, bit for bit :class:`gaitcore.golden.lwpr_bittrue.LwprBitTrue`.

    Parameters
    ----------
    config : LwprConfig
        The learner's settings; ``n_in`` 1..3 (the square root's radicand), ``max_fields``
        1..255, ``init_d`` and ``w_cutoff`` as the bit-true model accepts them.

    Members
    -------
    i : In(stream.Signature(StructLayout{op, x, y}))
        A command: ``op`` :data:`OP_PREDICT` (``y`` ignored) or :data:`OP_UPDATE`;
        ``x`` ``n_in`` words of lwpr_x, ``y`` lwpr_y.
    o : Out(stream.Signature(StructLayout{y}))
        Per command, the prediction at ``x`` (for an update, before it).
    n_fields : Out(range(max_fields + 1))
        Fields in use.
    refused : Out(REFUSED_WIDTH)
        Inputs that would have made a field with all in use (saturating).
    dump_req : In(stream.Signature(StructLayout{field, slot}))
        The read-out port: one stored word of a field (``slot`` as
        :attr:`.program.Program.slot_names` names them; a field at or past ``n_fields``
        holds no model state), read through a port of its own (no effect on the commands
        or the learning; read between commands to see one command's whole result): the
        datapath's second field-memory read port, in a clock its routine does not use
        it (every clock when no command runs; a NOP's during one), so no block RAM more.
    dump : Out(stream.Signature(StructLayout{word}))
        Per request, the word (signed, the program's width), three clocks after it when
        no command runs.
    """

    def __init__(self, config: LwprConfig = LwprConfig()):
        if not isinstance(config, LwprConfig):
            raise TypeError(f"config must be an LwprConfig, got {config!r}")
        if not 1 <= config.n_in <= 3:
            raise ValueError(f"config.n_in must be in [1, 3] for the core (u . u fits the "
                             f"60-bit square root), got {config.n_in}")
        if not 1 <= config.max_fields <= MAX_FIELDS:
            raise ValueError(f"config.max_fields must be in [1, {MAX_FIELDS}], got "
                             f"{config.max_fields}")
        self._cfg = config
        self._prog = Program(config)
        # The dividers' clocks (Divider.latency) without building throwaway cores.
        self._unit_latency = {unit: divide_clocks(fmts[2]) for unit, fmts in DIVISIONS.items()}
        self._unit_latency[None] = IsqrtConfig(SQRT_WIDTH).latency("iterative")
        self._mean_latency = divide_clocks(Y)
        super().__init__({
            "i": In(stream.Signature(data.StructLayout({
                "op": unsigned(1), "x": data.ArrayLayout(shape(X), config.n_in),
                "y": shape(Y)}))),
            "o": Out(stream.Signature(data.StructLayout({"y": shape(Y)}))),
            "n_fields": Out(range(config.max_fields + 1)),
            "refused": Out(REFUSED_WIDTH),
            **dump_members(self._prog),
        })

    @property
    def config(self) -> LwprConfig:
        return self._cfg

    @property
    def program(self) -> Program:
        return self._prog

    def routine_clocks(self, name: str) -> int:
        """Clocks from a routine's call to its ``done``: its instructions, the pipeline's
        depth (STORE_STAGE and the ROM's registered word) and the call's clock, plus every
        division's and root's latency and a clock (the pipeline is held for them)."""
        code = self._prog.routines[name]
        units = sum(self._unit_latency[i.unit if i.op == Op.DIV else None] + 1
                    for i in code if i.op in (Op.DIV, Op.SQRT))
        return len(code) + STORE_STAGE + 2 + units

    def answer_clocks(self, fields: int, active: int) -> int:
        """Clocks from a command's acceptance to its answer's ``valid``: the prologue (and
        the handshake), each field's kernel, each taking part's share of the prediction,
        and the final division when one does."""
        c = self.routine_clocks
        return (c("prologue") + 3 + fields * c("kernel") + active * c("predict")
                + (self._mean_latency if active else 0))

    def command_clocks(self, update: bool, fields: int, active: int,
                       made: bool = False) -> int:
        """Clocks from a command's acceptance to the core's ``i.ready`` for the next (the
        answer taken at once): an update adds each taking part's update, a clock per field
        not taking part, 2, and for a new field its reset and first update."""
        n = self.answer_clocks(fields, active) + 1
        if update:
            c = self.routine_clocks
            n += active * c("update") + (fields - active) + 1
            n += (c("create") + c("update") - 1) if made else 0
        return n

    def clocks_of_ops(self, ops, update: bool) -> tuple[int, int]:
        """``(answer_clocks, command_clocks)`` of the command whose model operations are
        ``ops`` (:attr:`gaitcore.golden.lwpr_bittrue.LwprBitTrue.ops` counted over it):
        ``F`` its kernels (table reads), ``U`` its field updates (rate divisions), ``A``
        the fields taking part from its products (7 a kernel, 19 a prediction, 84 an
        update; the model's, checked for ``n_in`` 3 only)."""
        if self._cfg.n_in != 3:
            raise ValueError("clocks_of_ops counts products for n_in = 3")
        fields, updated = ops.get("table", 0), ops.get("div_rate", 0)
        active, rest = divmod(ops.get("mul", 0) - 7 * fields - 84 * updated, 19)
        if rest or (update and updated < active):
            raise ValueError(f"ops {dict(ops)} are not one command's")
        return (self.answer_clocks(fields, active),
                self.command_clocks(update, fields, active, update and updated > active))

    @property
    def latency(self) -> str:
        """The clocks in words (docs/balance.md), from :meth:`command_clocks`: they depend
        on the fields."""
        c = self.routine_clocks
        pro, mean = c("prologue") + 3, self._mean_latency
        return (f"predict: {pro} + {c('kernel')} F + {c('predict')} A + {mean} clocks "
                f"({pro} + {c('kernel')} F with no field taking part) for F fields of "
                f"which A take part; update: the same, then {c('update')} A + (F - A) + 2 "
                f"clocks, + {c('create') + c('update') - 1} when it makes a field")

    @property
    def interval(self) -> str:
        return ("one command at a time: the next is taken when the last and its update are "
                "done, clocks as latency")

    def port_docs(self) -> dict:
        n = self._cfg.n_in
        return {
            "i.payload.op": {"format": None, "unit": "enum",
                             "meaning": "0 predict, 1 update (learn y at x)"},
            **{f"i.payload.x.{j}": {"format": X, "unit": "1",
                                    "meaning": f"input {j} divided by norm_in"}
               for j in range(n)},
            "i.payload.y": {"format": Y, "unit": "1", "meaning": "target (update only)"},
            "o.payload.y": {"format": Y, "unit": "1",
                            "meaning": "prediction at x (for an update, before it)"},
            "n_fields": {"format": None, "unit": "count", "meaning": "receptive fields in use"},
            "refused": {"format": None, "unit": "count",
                        "meaning": "inputs refused a field with all in use (saturating)"},
            **dump_docs(),
        }

    def elaborate(self, platform):
        m = Module()
        cfg, prog, codes = self._cfg, self._prog, self._prog.codes
        m.submodules.dp = dp = Datapath(prog, cfg.max_fields)
        m.submodules.mean = mean = Divider(ACC_NUM, ACC_DEN, Y)

        op = Signal()
        k = Signal(range(cfg.max_fields + 1))
        active = Signal(cfg.max_fields)
        gen = Signal()
        den = Signal(shape(ACC_DEN))
        result = Signal(shape(Y))
        n_fields = Signal(range(cfg.max_fields + 1))
        refused = Signal(REFUSED_WIDTH)
        m.d.comb += [self.n_fields.eq(n_fields), self.refused.eq(refused),
                     dp.field.eq(k), mean.i.payload.num.eq(dp.num),
                     mean.i.payload.den.eq(den), mean.o.ready.eq(1)]

        with m.If(self.o.valid & self.o.ready):
            m.d.sync += self.o.valid.eq(0)
        self._dump(m, dp)

        def call(routine, then):
            m.d.comb += [dp.start.eq(1), dp.entry.eq(prog.entry[routine])]
            m.next = then

        with m.FSM():
            with m.State("IDLE"):
                m.d.comb += self.i.ready.eq(1)
                with m.If(self.i.valid):
                    p = self.i.payload
                    m.d.sync += [op.eq(p.op), dp.x.eq(p.x), dp.y.eq(p.y), k.eq(0),
                                 active.eq(0), gen.eq(0), den.eq(0)]
                    m.d.comb += dp.clear.eq(1)
                    m.next = "PROLOGUE"
            with m.State("PROLOGUE"):
                call("prologue", "PROLOGUE_WAIT")
            with m.State("PROLOGUE_WAIT"):
                with m.If(dp.done):
                    m.next = "KERNEL"
            with m.State("KERNEL"):
                with m.If(k == n_fields):
                    m.next = "MEAN"
                with m.Else():
                    call("kernel", "KERNEL_WAIT")
            with m.State("KERNEL_WAIT"):
                with m.If(dp.done):
                    with m.If(dp.w > codes.w_gen):
                        m.d.sync += gen.eq(1)
                    with m.If(dp.w > codes.w_cutoff):
                        m.d.sync += [den.eq(den + dp.w), active.bit_select(k, 1).eq(1)]
                        m.next = "PREDICT"
                    with m.Else():
                        m.d.sync += k.eq(k + 1)
                        m.next = "KERNEL"
            with m.State("PREDICT"):
                call("predict", "PREDICT_WAIT")
            with m.State("PREDICT_WAIT"):
                with m.If(dp.done):
                    m.d.sync += k.eq(k + 1)
                    m.next = "KERNEL"
            with m.State("MEAN"):
                with m.If(den == 0):
                    m.d.sync += result.eq(0)
                    m.next = "OUT"
                with m.Else():
                    m.d.comb += mean.i.valid.eq(1)
                    with m.If(mean.i.ready):
                        m.next = "MEAN_WAIT"
            with m.State("MEAN_WAIT"):
                with m.If(mean.o.valid):
                    m.d.sync += result.eq(mean.o.payload.q)
                    m.next = "OUT"
            with m.State("OUT"):
                with m.If(~self.o.valid | self.o.ready):
                    m.d.sync += [self.o.payload.y.eq(result), self.o.valid.eq(1), k.eq(0)]
                    with m.If(op == OP_UPDATE):
                        m.next = "UPDATE"
                    with m.Else():
                        m.next = "IDLE"
            with m.State("UPDATE"):
                with m.If(k == n_fields):
                    m.next = "CREATE"
                with m.Elif(active.bit_select(k, 1)):
                    call("update", "UPDATE_WAIT")
                with m.Else():
                    m.d.sync += k.eq(k + 1)
            with m.State("UPDATE_WAIT"):
                with m.If(dp.done):
                    m.d.sync += k.eq(k + 1)
                    m.next = "UPDATE"
            with m.State("CREATE"):
                with m.If(gen):
                    m.next = "IDLE"
                with m.Elif(n_fields == cfg.max_fields):
                    with m.If(refused != (1 << REFUSED_WIDTH) - 1):
                        m.d.sync += refused.eq(refused + 1)
                    m.next = "IDLE"
                with m.Else():
                    call("create", "CREATE_WAIT")
            with m.State("CREATE_WAIT"):
                with m.If(dp.done):
                    m.next = "LEARN_NEW"
            with m.State("LEARN_NEW"):
                call("update", "LEARN_NEW_WAIT")
            with m.State("LEARN_NEW_WAIT"):
                with m.If(dp.done):
                    m.d.sync += n_fields.eq(n_fields + 1)
                    m.next = "IDLE"
        return m

    def _dump(self, m, dp):
        """The read-out port: the request's address registered, the field memory's word
        read through the datapath's borrowed port (:attr:`Datapath.peek_taken`), then
        registered into ``dump``."""
        fsb = ceil_log2(self._prog.field_slots)
        addr = Signal.like(dp.peek_addr, name="dump_addr")
        phase = Signal(2, name="dump_phase")
        m.d.comb += dp.peek_addr.eq(addr)
        with m.If(self.dump.valid & self.dump.ready):
            m.d.sync += self.dump.valid.eq(0)
        with m.Switch(phase):
            with m.Case(0):
                m.d.comb += self.dump_req.ready.eq(~self.dump.valid)
                with m.If(self.dump_req.valid & ~self.dump.valid):
                    req = self.dump_req.payload
                    m.d.sync += [addr.eq(Cat(req.slot[:fsb], req.field)), phase.eq(1)]
            with m.Case(1):      # the read port takes the address when it is free
                m.d.comb += dp.peek.eq(1)
                with m.If(dp.peek_taken):
                    m.d.sync += phase.eq(2)
            with m.Case(2):
                m.d.sync += [self.dump.payload.word.eq(dp.peek_data),
                             self.dump.valid.eq(1), phase.eq(0)]


def dump_members(prog: Program) -> dict:
    """The read-out port's members (``dump_req``, ``dump``) for ``prog``'s field memory."""
    return {
        "dump_req": In(stream.Signature(data.StructLayout({
            "field": unsigned(max(ceil_log2(prog.config.max_fields), 1)),
            "slot": unsigned(max(ceil_log2(prog.field_slots), 1))}))),
        "dump": Out(stream.Signature(data.StructLayout({"word": signed(prog.width)}))),
    }


def dump_docs() -> dict:
    """The read-out port's entries of ``port_docs``."""
    return {
        "dump_req.payload.field": {"format": None, "unit": "index",
                                   "meaning": "receptive field to read (< n_fields)"},
        "dump_req.payload.slot": {"format": None, "unit": "index",
                                  "meaning": "word of the field (Program.slot_names)"},
        "dump.payload.word": {"format": None, "unit": "code",
                              "meaning": "the field's stored word (its slot's format)"},
    }
