"""Paper 002's push-recovery controller as one core: IMU words to servo goals, bit for bit
:class:`gaitcore.golden.push_controller.BitTruePushController`.

One ``obs`` transaction per control tick in (gyro, a_x, a_z, the feet's lead, fell), one
``cmd`` out, with the model's sequence:

1. the pitch core (:class:`gaitcore.hdl.pitch.Pitch`) takes the IMU words: pitch, rate;
2. at a step start (the tick on which the oscillator latches its stride: the walk's first
   tick, then every ``2 ticks_half`` ticks), if a step is open it is closed: the step end
   ``(theta_E, S~, fallen)`` goes to the balance core (:class:`gaitcore.hdl.balance.
   Balance`) with ``theta_E`` this tick's pitch and ``S~ = sat(S_E - S_cmd)``, ``S_E`` the
   lead when the last sample's swing foot was the left one (the model's ``swing()``: the
   phase of the sample the previous tick made), ``sat(-lead)`` otherwise; the core waits
   until the balance core's ``learning`` drops (all of the step is learnt, as the model
   learns at once);
3. once the balance core's ``learning`` is low (it is, but on the first tick after a
   fall whose step is still learnt: that tick waits too), this tick's state words
   ``x = (theta, dtheta, S_cmd) / norm_in`` go to the balance core's store, then to its
   query: ``b = B(x)`` (``lwpr_y``; 0 without a query when
   ``learn`` is 0);
4. at a step start the stride ``A_p = sat_limit(S_cmd + (b << 4))`` is latched into the
   oscillator's ``stride`` input (the oscillator takes it at this tick's step);
5. the oscillator's tick and sample, the gait-to-IK glue (:mod:`gaitcore.hdl.gait_ik`,
   shared with :mod:`gaitcore.hdl.controller`), the IK left leg then right (both in
   flight with the pipelined IK's two lanes; one after the other with the iterative IK's
   one lane);
6. ``cmd``: the twelve goals and the tick's words.

A ``fell`` obs: pitch and rate as any tick; the running step (if any) ends there, with
``fallen = ~learn_falling_step`` (always fallen, i.e. nothing learnt, when ``learn`` is
0), and its learning ends before the cmd; the goals are held; ``walking`` drops.  Every
cmd is thus given with the map the model has after the same tick.  Until the next ``start`` strobe every obs is
consumed and answered with the held words, ``walking`` 0, and changes nothing (the model
refuses such a tick).  ``start`` (the model's ``reset()``): the pitch core is reset (its
next sample is a first one), the oscillator begins a new walk, the balance core keeps its
map and drops the states of a step still open (a walk restarted without a fall).

Configuration: ``osc_cfg`` (the oscillator's register image on the external tick,
``tick_div = 0``, as :mod:`gaitcore.hdl.controller` takes it; an image it cannot run is
consumed and raises ``osc_cfg_error``), and the host-held inputs ``learn``,
``learn_falling_step``, ``s_cmd``, ``limit`` and ``lift`` (:func:`settings_words` gives
their codes for a :class:`~gaitcore.golden.push_controller.PushSettings`).  The balance
map's build-time settings (LWPR configuration, eq. 4 and 5's constants, the store's
capacity) and the tick rate (the pitch core's constant) are constructor parameters.

The balance core does not expose eq. 4's gradient: the model's ``grad`` word is not in
``cmd`` (its effect is, through ``b``).
"""

from __future__ import annotations

from dataclasses import dataclass

from amaranth.hdl import Module, Mux, ResetInserter, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.balance import BalanceParams
from gaitcore.golden.balance_bittrue import MAX_CAPACITY, STEP_ERR, STORE_CAPACITY
from gaitcore.golden.gait_bittrue import PHI, POS, TICK_BITS
from gaitcore.golden.controller import OSC_MIN_TICKS_HALF
from gaitcore.golden.ik_bittrue import DEFAULT_IK, GOAL, IKConfig
from gaitcore.golden.lateral_bittrue import LateralCodes
from gaitcore.golden.lwpr import LwprConfig
from gaitcore.golden.lwpr_bittrue import X, Y
from gaitcore.golden.pitch import PitchConfig
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO, PITCH
from gaitcore.golden.push_controller import STATE_FRAC, PushSettings, state_constants
from gaitcore.golden.shared.geometry import JOINTS

from ..balance import Balance
from ..fixed import round_shift, saturate, shape
from ..gait_ik import leg_target, osc_cfg_gate, yaw_to_angle
from ..ik import LegIK
from ..lateral import Lateral
from ..oscillator import SWING_CODES, Oscillator
from ..pitch import Pitch

__all__ = ["PushController", "OBS_LAYOUT", "OBS_LAYOUT_LATERAL", "CMD_LAYOUT",
           "settings_words", "default_core"]

OBS_LAYOUT = data.StructLayout({
    "gyro": shape(GYRO), "ax": shape(ACCEL), "az": shape(ACCEL),
    "lead": shape(POS), "fell": unsigned(1)})

#: ``obs`` with the lateral reflex: the roll axis's words too (the model's ``gyro_x``,
#: ``ay``, ``az_roll``).
OBS_LAYOUT_LATERAL = data.StructLayout({
    "gyro": shape(GYRO), "ax": shape(ACCEL), "az": shape(ACCEL),
    "gyro_x": shape(GYRO), "ay": shape(ACCEL), "az_roll": shape(ACCEL),
    "lead": shape(POS), "fell": unsigned(1)})

CMD_LAYOUT = data.StructLayout({
    "goals": data.ArrayLayout(shape(GOAL), 12),
    "pitch": shape(PITCH),
    "rate": shape(GYRO),
    "b": shape(Y),
    "stride": shape(POS),
    "started": unsigned(1),
    "closed": unsigned(1),
    "walking": unsigned(1),
})

#: ``lwpr_y`` to ``gait_pos``: a left shift (exact; the model checks it at import).
_Y_TO_POS = POS.frac_bits - Y.frac_bits

#: Clocks from theta_r and rate_r (taken as PITCH_WAIT ends) to the state words: the
#: product, then its rounding.  DECIDE and at least one state (LEARN_WAIT) come between.
STATE_WORD_CLOCKS = 2

#: Clocks from obs_r (taken as IDLE ends) to the step end's size error before its
#: saturation: sat(-lead), the swing foot's choice, the difference with S_cmd.  PITCH and
#: the pitch core's latency (PITCH_WAIT) come between; DECIDE saturates it into s_err.
S_ERR_CLOCKS = 3


def settings_words(settings: PushSettings) -> dict:
    """The host-held input codes of ``settings``: ``learn``, ``learn_falling_step``,
    ``s_cmd``, ``limit``, ``lift`` (as :class:`BitTruePushController` encodes them)."""
    return {"learn": int(settings.learn),
            "learn_falling_step": int(settings.learn_falling_step),
            "s_cmd": int(POS.to_int(settings.s_cmd)),
            "limit": int(POS.to_int(settings.limit)),
            "lift": int(POS.to_int(settings.gait.lift_gait))}


def _scaled(m, code, k: int, name: str):
    """``sat(round_shift(code * k, STATE_FRAC))`` in ``lwpr_x`` (the model's state word),
    the product registered: ``k = odd 2**t``, so a power of two is a shift and otherwise
    the product by ``odd`` is a sum of shifted copies of ``code``, one per set bit (the
    defaults' 0.1 m scale gives ``odd`` = 5: one adder, no multiplier block).  Free
    running, two clocks from ``code`` to the word (:data:`STATE_WORD_CLOCKS`)."""
    t = (k & -k).bit_length() - 1 if k else 0
    odd = k >> t if k else 0
    prod = Signal(signed(len(code) + max(odd.bit_length(), 1) + 1), name=f"{name}_prod")
    terms = [code << i for i in range(odd.bit_length()) if (odd >> i) & 1]
    m.d.sync += prod.eq(sum(terms[1:], terms[0]) if terms else 0)
    # the rounding and saturation registered too (timing: no adder chain from the
    # product into the store's block RAM or the LWPR core's input)
    out = Signal(shape(X), name=name)
    m.d.sync += out.eq(saturate(round_shift(prod, STATE_FRAC - t), X))
    return out


@dataclass
class _Regs:
    """The controller's registers and the signals its parts share."""
    walking: Signal
    step_open: Signal
    until: Signal        # ticks to the next step start (0: this one)
    last_left: Signal    # the last sample's swing foot was the left
    stride: Signal
    resp: Signal
    obs: Signal
    theta: Signal
    rate: Signal
    neg_lead: Signal
    size: Signal
    size_err: Signal
    s_err: Signal
    fallen: Signal
    sample: Signal
    side: Signal
    prep: Signal | None = None
    prep_done: int | None = None

    @classmethod
    def create(cls, osc_sample_shape, obs_layout) -> _Regs:
        return cls(walking=Signal(name="walking_r"), step_open=Signal(name="step_open"),
                   until=Signal(TICK_BITS + 1, name="until"),
                   last_left=Signal(name="last_left"),
                   stride=Signal(shape(POS), name="stride_r"),
                   resp=Signal(CMD_LAYOUT, name="resp"),
                   obs=Signal(obs_layout, name="obs_r"),
                   theta=Signal(shape(PITCH), name="theta_r"),
                   rate=Signal(shape(GYRO), name="rate_r"),
                   neg_lead=Signal(shape(POS), name="neg_lead"),
                   size=Signal(shape(POS), name="step_size"),
                   size_err=Signal(signed(POS.width + 1), name="step_size_err"),
                   s_err=Signal(shape(STEP_ERR), name="s_err"),
                   fallen=Signal(name="fallen"),
                   sample=Signal(osc_sample_shape, name="sample"),
                   side=Signal(name="side"))


class PushController(wiring.Component):
    """Pitch estimator -> balance map (step-end learning) -> stride -> oscillator -> IK.

    Parameters
    ----------
    lwpr : LwprConfig
        The balance map (``n_in`` 3: pitch, rate, S_cmd over ``norm_in``).
    balance : BalanceParams, optional
        Eq. 4 and 5's constants (default: the paper's).
    capacity : int, optional
        States the balance core stores per step (default 64).
    tick_hz : float, optional
        The control tick rate (the pitch core's constants).
    ik_arch : str
        The IK's CORDIC and square root (``"iterative"``, ``"pipelined"``: bit-identical).
    ik_config : IKConfig
    lateral : LateralCodes or None
        The lateral reflex (:class:`gaitcore.hdl.lateral.Lateral`, between the
        oscillator's sample and the IK glue), built for these codes (gain, limit, nominal
        roll, blend ROM; ``osc_cfg`` must then run their gait's ``ticks_half``); None
        (default): no reflex, ``obs`` without the roll axis's words.
    phi_input : bool
        With a ``phi`` input (gait_phi, held by the host or a turning learner; the
        oscillator latches it at each step as it latches the stride); False (default):
        phi is 0 and there is no such port.

    Members
    -------
    obs : In(stream.Signature(OBS_LAYOUT or OBS_LAYOUT_LATERAL))
        One per control tick: ``gyro`` (imu_gyro), ``ax``, ``az`` (imu_accel), with the
        reflex ``gyro_x`` (imu_gyro), ``ay``, ``az_roll`` (imu_accel), then ``lead``
        (gait_pos: 2 (p_left - p_right) . heading), ``fell``.
    cmd : Out(stream.Signature(CMD_LAYOUT))
        One per obs: twelve goals (left hip yaw .. ankle roll, then right), ``pitch``,
        ``rate``, ``b`` (the tick's B(x), lwpr_y), ``stride`` (the running step's A_p,
        gait_pos), ``started`` (this tick latched a step), ``closed`` (this tick closed a
        step), ``walking`` (0 on a fall and until ``start``).
    start : In(1)
        Strobe between ticks: a walk starts (the model's ``reset()``).
    osc_cfg : In
        The oscillator's register image (``tick_div`` 0); taken while it is idle.
    learn, learn_falling_step : In(1)
    s_cmd, limit, lift : In(gait_pos)
        Held by the host (:func:`settings_words`).
    walking, learning, osc_cfg_error : Out(1)
    n_fields, refused, dropped : Out
        The balance core's status.
    dump_req, dump : In, Out
        The balance map's read-out port (:class:`gaitcore.hdl.lwpr.Lwpr`'s): one stored
        word of a receptive field per request (``field``, ``slot``), no effect on the
        learning; :meth:`gaitcore.hdl.lwpr.program.Program.field_image` gives the model's.
    """

    def __init__(self, lwpr: LwprConfig, balance: BalanceParams | None = None,
                 capacity: int = STORE_CAPACITY, tick_hz: float = 100.0,
                 ik_arch: str = "iterative", ik_config: IKConfig = DEFAULT_IK,
                 lateral: LateralCodes | None = None, phi_input: bool = False):
        if not isinstance(lwpr, LwprConfig) or lwpr.n_in != 3:
            raise ValueError(f"lwpr must be an LwprConfig with n_in 3 (pitch, rate, S_cmd), "
                             f"got {lwpr!r}")
        if not isinstance(capacity, int) or not 1 <= capacity <= MAX_CAPACITY:
            raise ValueError(f"capacity must be an integer in [1, {MAX_CAPACITY}], "
                             f"got {capacity!r}")
        if lateral is not None:
            if not isinstance(lateral, LateralCodes):
                raise TypeError(f"lateral must be a LateralCodes or None, got {lateral!r}")
            if lateral.params.tick_rate != tick_hz:
                raise ValueError(f"lateral: its gait runs at {lateral.params.tick_rate} Hz, "
                                 f"the core at tick_hz {tick_hz}")
            if lateral.params.ticks_half < OSC_MIN_TICKS_HALF:
                raise ValueError(f"lateral: its gait's ticks_half must be at least "
                                 f"{OSC_MIN_TICKS_HALF}")
        self._k = state_constants(lwpr.norm_in)
        self._ik_cfg = ik_config
        self.pitch = Pitch(PitchConfig(tick_hz=tick_hz))
        # the step end's registered stages settle while the pitch core runs (PITCH is one
        # clock, PITCH_WAIT at least the pitch core's latency)
        assert 1 + self.pitch.latency >= S_ERR_CLOCKS, self.pitch.latency
        self.balance = Balance(lwpr, balance, capacity=capacity)
        self.osc = Oscillator()
        self.ik = LegIK(ik_config, arch=ik_arch)
        self.lateral = None if lateral is None else Lateral(lateral)
        self._obs_layout = OBS_LAYOUT if lateral is None else OBS_LAYOUT_LATERAL
        self._phi_input = bool(phi_input)
        bal = self.balance.signature.members
        phi = {"phi": In(shape(PHI))} if self._phi_input else {}
        super().__init__({
            "obs": In(stream.Signature(self._obs_layout)),
            "cmd": Out(stream.Signature(CMD_LAYOUT)),
            "start": In(1),
            "osc_cfg": In(self.osc.cfg.signature.flip()),
            "learn": In(1),
            "learn_falling_step": In(1),
            "s_cmd": In(shape(POS)),
            "limit": In(shape(POS)),
            "lift": In(shape(POS)),
            "walking": Out(1),
            "learning": Out(1),
            "osc_cfg_error": Out(1),
            "n_fields": Out(bal["n_fields"].shape),
            "refused": Out(bal["refused"].shape),
            "dropped": Out(bal["dropped"].shape),
            "dump_req": In(bal["dump_req"].signature.flip()),
            "dump": Out(bal["dump"].signature),
            **phi,
        })

    @classmethod
    def from_settings(cls, settings: PushSettings, capacity: int = STORE_CAPACITY,
                      **kw) -> PushController:
        """The core of a model's settings (the host-held words: :func:`settings_words`),
        with the lateral reflex when ``settings.lateral`` is set."""
        lateral = (None if settings.lateral is None
                   else LateralCodes(settings.lateral, settings.gait))
        return cls(settings.lwpr, settings.balance, capacity=capacity,
                   tick_hz=settings.gait.tick_rate, lateral=lateral, **kw)

    @property
    def latency(self) -> str:
        return (f"per tick, obs to cmd: the pitch core ({self.pitch.latency} clocks), a few "
                f"FSM clocks, the balance core's state and query (its LWPR prediction), the "
                f"oscillator's sample ({self.osc.max_cycles_per_sample} clocks), the IK "
                f"input's settling and the IK ({self.ik.latency}) per leg; at a step start "
                f"also the whole step's learning (per stored state one LWPR prediction and "
                f"one update: docs/balance.md)")

    @property
    def interval(self) -> str:
        return "one obs per tick: the next is taken the clock after cmd is taken"

    def port_docs(self) -> dict:
        docs = {
            "obs.payload.gyro": {"format": GYRO, "unit": "rad/s",
                                 "meaning": "pitch rate, positive pitching forward"},
            "obs.payload.ax": {"format": ACCEL, "unit": "g",
                               "meaning": "specific force, body x"},
            "obs.payload.az": {"format": ACCEL, "unit": "g",
                               "meaning": "specific force, body z"},
            "obs.payload.lead": {"format": POS, "unit": "m",
                                 "meaning": "feet's lead 2 (p_left - p_right) . heading"},
            "obs.payload.fell": {"format": None, "unit": "flag",
                                 "meaning": "the plant saw a fall: the step ends here"},
            **{f"cmd.payload.goals.{k}": {
                "format": GOAL, "unit": "tick",
                "meaning": f"servo goal position, {('left', 'right')[k // 6]} "
                           f"{JOINTS[k % 6]}"} for k in range(12)},
            "cmd.payload.pitch": {"format": PITCH, "unit": "rad",
                                  "meaning": "estimated trunk pitch"},
            "cmd.payload.rate": {"format": GYRO, "unit": "rad/s",
                                 "meaning": "estimated pitch rate"},
            "cmd.payload.b": {"format": Y, "unit": "1",
                              "meaning": "B(x) at this tick's state (0 without learning)"},
            "cmd.payload.stride": {"format": POS, "unit": "m",
                                   "meaning": "stride A_p of the running step"},
            "cmd.payload.started": {"format": None, "unit": "flag",
                                    "meaning": "this tick latched a step"},
            "cmd.payload.closed": {"format": None, "unit": "flag",
                                   "meaning": "this tick closed a step"},
            "cmd.payload.walking": {"format": None, "unit": "flag",
                                    "meaning": "0 on a fall and until start"},
            "start": {"format": None, "unit": "",
                      "meaning": "strobe: a walk starts (estimator and gait restart)"},
            "learn": {"format": None, "unit": "flag",
                      "meaning": "0: B forced to 0, nothing learnt"},
            "learn_falling_step": {"format": None, "unit": "flag",
                                   "meaning": "the step a fall ends is learnt from"},
            "s_cmd": {"format": POS, "unit": "m", "meaning": "commanded step size S_cmd"},
            "limit": {"format": POS, "unit": "m", "meaning": "|A_p| bound, >= 0"},
            "lift": {"format": POS, "unit": "m", "meaning": "gait lift H^G of every step"},
            "walking": {"format": None, "unit": "flag", "meaning": "a walk goes on"},
            "learning": {"format": None, "unit": "flag",
                         "meaning": "the balance core learns a step"},
            "osc_cfg_error": {"format": None, "unit": "flag",
                              "meaning": "sticky: an osc_cfg image was refused"},
        }
        if self._phi_input:
            docs["phi"] = {"format": PHI, "unit": "deg",
                           "meaning": "turning direction phi, latched at each step"}
        if self.lateral is not None:
            lat = self.lateral.port_docs()
            docs.update({"obs.payload.gyro_x": lat["imu.payload.gyro_x"],
                         "obs.payload.ay": lat["imu.payload.ay"],
                         "obs.payload.az_roll": lat["imu.payload.az"]})
        for key, doc in self.osc.port_docs().items():
            if key == "cfg" or key.startswith("cfg."):
                docs["osc_cfg" + key[3:]] = doc
        for key, doc in self.balance.port_docs().items():
            if key in ("n_fields", "refused", "dropped") or key.startswith("dump"):
                docs[key] = doc
        return docs

    def elaborate(self, platform):
        m = Module()
        # start resets the pitch core: its next sample is a first one (the model's reset)
        m.submodules.pitch = ResetInserter(self.start)(self.pitch)
        m.submodules.balance = self.balance
        m.submodules.osc = self.osc
        m.submodules.ik = self.ik
        if self.lateral is not None:
            # start resets the reflex too (its estimator and its blend: the model's reset)
            m.submodules.lateral = ResetInserter(self.start)(self.lateral)
            wiring.connect(m, self.osc.o, self.lateral.i)
        r = _Regs.create(self.osc.o.payload.shape(), self._obs_layout)
        ticks_half = self._configuration(m)
        self._held(m, r)
        self._words(m, r)
        self._ik_input(m, r)
        seq = self._ik_sequencing(m, r)
        with m.FSM(name="push"):
            self._sense_and_decide(m, r)
            self._balance_states(m, r)
            self._latch(m, r, ticks_half)
            self._sample_and_solve(m, r, seq)
        return m

    def _configuration(self, m):
        """``osc_cfg`` through the shared gate; the step length in ticks snooped from the
        image taken; the status outputs.  Returns ``ticks_half``."""
        osc, bal = self.osc, self.balance
        # with the reflex, only its gait's phase length (its ROMs' and counters')
        ok = osc_cfg_gate(m, osc, self.osc_cfg, None if self.lateral is None
                          else self.lateral.codes.params.ticks_half)
        ticks_half = Signal(TICK_BITS - 1)
        with m.If(osc.cfg.valid & osc.cfg.ready):
            m.d.sync += [ticks_half.eq(self.osc_cfg.payload.ticks_half),
                         self.osc_cfg_error.eq(0)]
        with m.If(self.osc_cfg.valid & ~ok):
            m.d.sync += self.osc_cfg_error.eq(1)
        m.d.comb += [self.n_fields.eq(bal.n_fields), self.refused.eq(bal.refused),
                     self.dropped.eq(bal.dropped), self.learning.eq(bal.learning)]
        wiring.connect(m, wiring.flipped(self.dump_req), bal.dump_req)
        wiring.connect(m, bal.dump, wiring.flipped(self.dump))
        return ticks_half

    def _held(self, m, r):
        """What the controller keeps between ticks, and the oscillator's held inputs."""
        osc = self.osc
        m.d.comb += [self.walking.eq(r.walking), osc.start.eq(self.start),
                     osc.stride.eq(r.stride), osc.lift.eq(self.lift),
                     osc.phi.eq(self.phi if self._phi_input else 0),
                     self.cmd.payload.eq(r.resp)]
        # start drops the open step's stored states (the model's reset()), the map kept
        m.d.comb += self.balance.clear.eq(self.start)
        with m.If(self.start):
            m.d.sync += [r.walking.eq(1), r.step_open.eq(0), r.until.eq(0),
                         r.last_left.eq(0)]

    def _words(self, m, r):
        """The tick's words into the pitch and balance cores: the IMU words, the state
        words, the step end's."""
        pitch, bal = self.pitch, self.balance
        m.d.comb += [pitch.i.payload.gyro.eq(r.obs.gyro), pitch.i.payload.ax.eq(r.obs.ax),
                     pitch.i.payload.az.eq(r.obs.az)]
        if self.lateral is not None:
            imu = self.lateral.imu.payload
            m.d.comb += [imu.gyro_x.eq(r.obs.gyro_x), imu.ay.eq(r.obs.ay),
                         imu.az.eq(r.obs.az_roll)]
        # State words: the products and their rounding registered (free running) from
        # theta, rate, S_cmd; settled STATE_WORD_CLOCKS after the estimate is taken
        # (DECIDE and LEARN_WAIT come in between).
        xs = [_scaled(m, v, k, f"x{j}") for j, (v, k) in
              enumerate(zip((r.theta, r.rate, self.s_cmd), self._k))]
        m.d.comb += [bal.state.payload.x[j].eq(x) for j, x in enumerate(xs)]
        m.d.comb += [bal.query.payload.x[j].eq(x) for j, x in enumerate(xs)]
        # The step end's size error in registered stages from obs_r (timing), free
        # running: sat(-lead), the last swing foot's choice, the difference with S_cmd;
        # settled long before DECIDE saturates it into s_err (the pitch core runs between).
        m.d.sync += [r.neg_lead.eq(saturate(-r.obs.lead, POS)),
                     r.size.eq(Mux(r.last_left, r.obs.lead, r.neg_lead)),
                     r.size_err.eq(r.size - self.s_cmd)]
        m.d.comb += [bal.step.payload.theta_e.eq(r.theta), bal.step.payload.s_err.eq(r.s_err),
                     bal.step.payload.fallen.eq(r.fallen)]

    def _ik_input(self, m, r):
        """The IK's input from the sample (the glue shared with hdl/controller.py)."""
        ik = self.ik
        lx, ly, lz, fyaw = leg_target(m, r.sample, r.side, self._ik_cfg)
        yaw, r.prep, r.prep_done = yaw_to_angle(m, fyaw, self._ik_cfg)
        m.d.comb += [ik.i.payload.side.eq(r.side), ik.i.payload.lx.eq(lx),
                     ik.i.payload.ly.eq(ly), ik.i.payload.lz.eq(lz),
                     ik.i.payload.yaw.eq(yaw)]

    def _sense_and_decide(self, m, r):
        """IDLE to DECIDE: take obs, the pitch core's estimate, then where the tick goes."""
        pitch, resp, obs = self.pitch, r.resp, r.obs
        with m.State("IDLE"):
            m.d.comb += self.obs.ready.eq(1)
            with m.If(self.obs.valid):
                m.d.sync += [obs.eq(self.obs.payload), resp.started.eq(0),
                             resp.closed.eq(0)]
                with m.If(r.walking & ~self.start):
                    m.next = "PITCH"
                with m.Else():
                    m.d.sync += resp.walking.eq(0)
                    m.next = "RESPOND"

        estimate = [r.theta.eq(pitch.o.payload.pitch), r.rate.eq(pitch.o.payload.rate),
                    resp.pitch.eq(pitch.o.payload.pitch), resp.rate.eq(pitch.o.payload.rate)]
        if self.lateral is None:
            with m.State("PITCH"):
                m.d.comb += pitch.i.valid.eq(1)
                with m.If(pitch.i.ready):
                    m.next = "PITCH_WAIT"

            with m.State("PITCH_WAIT"):
                m.d.comb += pitch.o.ready.eq(1)
                with m.If(pitch.o.valid):
                    m.d.sync += estimate
                    m.next = "DECIDE"
        else:
            # The pitch and the roll, each core's stream on its own (they run in step,
            # but each transfer is made once): the roll is the reflex's before this
            # tick's sample reaches it.
            lat = self.lateral
            self._both(m, "PITCH", "PITCH_WAIT", (pitch.i, lat.imu), sink=True)
            self._both(m, "PITCH_WAIT", "DECIDE", (pitch.o, lat.roll), sink=False,
                       on_transfer=(estimate, []))

        with m.State("DECIDE"):
            m.d.sync += [r.s_err.eq(saturate(r.size_err, STEP_ERR)),
                         r.fallen.eq(~self.learn | (obs.fell & ~self.learn_falling_step))]
            with m.If(obs.fell):
                with m.If(r.step_open):
                    m.next = "STEP_FELL"
                with m.Else():
                    m.next = "FELL"
            with m.Elif((r.until == 0) & r.step_open):
                m.next = "STEP"
            with m.Else():
                # the first tick after a fall's step end waits for its learning too
                m.next = "LEARN_WAIT"

    @staticmethod
    def _both(m, state, nxt, ports, sink: bool, on_transfer=None):
        """State ``state``: one transfer on each of ``ports`` (into them when ``sink``,
        out of them otherwise), in any order, then ``nxt``; ``on_transfer[k]``: the sync
        statements of port ``k``'s transfer."""
        done = [Signal(name=f"{state.lower()}_done{k}") for k in range(len(ports))]
        with m.State(state):
            now = []
            for k, (port, d) in enumerate(zip(ports, done)):
                if sink:
                    m.d.comb += port.valid.eq(~d)
                    now.append(d | port.ready)
                else:
                    m.d.comb += port.ready.eq(~d)
                    now.append(d | port.valid)
                if on_transfer is not None and on_transfer[k]:
                    with m.If(~d & (port.ready if sink else port.valid)):
                        m.d.sync += on_transfer[k]
            all_done = now[0]
            for x in now[1:]:
                all_done = all_done & x
            with m.If(all_done):
                m.d.sync += [d.eq(0) for d in done]
                m.next = nxt
            with m.Else():
                m.d.sync += [d.eq(x) for d, x in zip(done, now)]

    def _balance_states(self, m, r):
        """The step end (a fall's, or a step start's) and its learning; the state and the
        query."""
        bal, resp = self.balance, r.resp
        # A fall's step and a step start's step end the same way; the fall's is learnt
        # before the fall's cmd, as at a step start.
        for name, nxt in (("STEP_FELL", "FELL_LEARN"), ("STEP", "LEARN_WAIT")):
            with m.State(name):
                m.d.comb += bal.step.valid.eq(1)
                with m.If(bal.step.ready):
                    m.d.sync += resp.closed.eq(1)
                    m.next = nxt

        with m.State("FELL_LEARN"):
            with m.If(~bal.learning):
                m.next = "FELL"

        with m.State("FELL"):
            m.d.sync += [r.walking.eq(0), r.step_open.eq(0), resp.walking.eq(0)]
            m.next = "RESPOND"

        with m.State("LEARN_WAIT"):
            # learning rises the clock after the step end is taken (when anything is
            # to be learnt) and drops once the last update is answered: the map is the
            # whole step's, as the model's (it learns at once) before any query
            with m.If(~bal.learning):
                m.next = "STATE"

        with m.State("STATE"):
            m.d.comb += bal.state.valid.eq(1)
            with m.If(bal.state.ready):
                with m.If(self.learn):
                    m.next = "QUERY"
                with m.Else():
                    m.d.sync += resp.b.eq(0)
                    m.next = "SETTLE_SUM"

        with m.State("QUERY"):
            m.d.comb += bal.query.valid.eq(1)
            with m.If(bal.query.ready):
                m.next = "ACT"

        with m.State("ACT"):
            m.d.comb += bal.act.ready.eq(1)
            with m.If(bal.act.valid):
                m.d.sync += resp.b.eq(bal.act.payload.a)
                m.next = "SETTLE_SUM"

    def _latch(self, m, r, ticks_half):
        """At a step start ``A_p = sat_limit(S_cmd + (b << 4))`` becomes the stride.

        The sum and the limit run freely in a register each (timing: in one clock from
        the FSM they were the critical path); the two states before ``LATCH`` let them
        settle on the tick's ``b``, which STATE or ACT has just written."""
        resp, lim = r.resp, self.limit
        a = Signal(signed(POS.width + 2), name="a_p")
        clamped = Signal(shape(POS), name="a_p_limited")
        m.d.sync += [a.eq(self.s_cmd + (resp.b << _Y_TO_POS)),
                     clamped.eq(Mux(a > lim, lim, Mux(a < -lim, -lim, a)))]
        with m.State("SETTLE_SUM"):
            m.next = "SETTLE_LIMIT"
        with m.State("SETTLE_LIMIT"):
            m.next = "LATCH"
        with m.State("LATCH"):
            with m.If(r.until == 0):
                m.d.sync += [r.stride.eq(clamped), resp.stride.eq(clamped),
                             resp.started.eq(1), r.step_open.eq(1),
                             r.until.eq((ticks_half << 1) - 1)]
            with m.Else():
                m.d.sync += r.until.eq(r.until - 1)
            m.next = "TICK"

    def _ik_sequencing(self, m, r):
        """The sample, the IK sequencing (``side``, ``prep``), the IK handshakes and the
        goals, decoded from flag registers of their own: one per state from SAMPLE to
        IK_COLLECT_RIGHT, one-hot beside the FSM's state (:meth:`_sample_and_solve` sets
        a state's flag where the FSM enters it and clears it where the FSM leaves).

        Timing: the FSM state's binary decode, with its fan-out over the whole core, fed
        the sequencing registers and was the critical path.  No clock is added.  Returns
        (go, ik_in): ``go(state)`` is the transition that keeps the flags, ``ik_in`` the
        IK input's handshake."""
        osc, ik, resp = self.osc, self.ik, r.resp
        # the oscillator's sample, through the reflex when it is on
        src = osc.o if self.lateral is None else self.lateral.o
        overlap = ik.lanes >= 2
        names = ("SAMPLE", "IK_LEFT", "IK_RIGHT", "IK_COLLECT_LEFT", "IK_COLLECT_RIGHT")
        at = {n: Signal(name=f"at_{n.lower()}") for n in names}

        def go(nxt):
            # every transition into or out of a flagged state is one of these
            m.next = nxt
            m.d.sync += [f.eq(int(n == nxt)) for n, f in at.items()]

        take_sample = Signal()
        ik_in = Signal()
        next_leg = Signal()
        m.d.comb += [
            src.ready.eq(at["SAMPLE"]),
            take_sample.eq(at["SAMPLE"] & src.valid),
            ik.i.valid.eq((at["IK_LEFT"] | at["IK_RIGHT"]) & (r.prep == r.prep_done)),
            ik_in.eq(ik.i.valid & ik.i.ready),
            ik.o.ready.eq(at["IK_COLLECT_LEFT"] | at["IK_COLLECT_RIGHT"]),
            # the right leg's input: at once (two lanes), once the left leg's result is
            # taken (one lane)
            next_leg.eq(at["IK_LEFT"] & ik_in if overlap
                        else at["IK_COLLECT_LEFT"] & ik.o.valid),
        ]
        with m.If(take_sample):
            m.d.sync += [r.sample.eq(src.payload), r.side.eq(0), r.prep.eq(0),
                         r.last_left.eq(src.payload.swing == SWING_CODES["L"]),
                         resp.walking.eq(1)]
        with m.Elif(next_leg):
            m.d.sync += [r.side.eq(1), r.prep.eq(0)]
        for name, base in (("IK_COLLECT_LEFT", 0), ("IK_COLLECT_RIGHT", 6)):
            with m.If(at[name] & ik.o.valid):
                goals = ik.o.payload.goals
                m.d.sync += [resp.goals[base + k].eq(getattr(goals, j))
                             for k, j in enumerate(JOINTS)]
        return go, ik_in

    def _sample_and_solve(self, m, r, seq):
        """The oscillator's tick and sample, the IK left leg then right (the sequencing
        and the words: :meth:`_ik_sequencing`), the cmd."""
        go, ik_in = seq
        # Two IK lanes (pipelined): both legs in flight, then both collected.  One
        # lane (iterative): it takes the right leg only once the left one's result is
        # taken, so each leg is solved and collected in turn.
        overlap = self.ik.lanes >= 2
        osc, ik = self.osc, self.ik
        with m.State("TICK"):
            m.d.comb += osc.tick.eq(1)
            go("SAMPLE")

        with m.State("SAMPLE"):
            with m.If((osc.o if self.lateral is None else self.lateral.o).valid):
                go("IK_LEFT")

        with m.State("IK_LEFT"):
            with m.If(ik_in):
                go("IK_RIGHT" if overlap else "IK_COLLECT_LEFT")

        with m.State("IK_RIGHT"):
            with m.If(ik_in):
                go("IK_COLLECT_LEFT" if overlap else "IK_COLLECT_RIGHT")

        for name, nxt in (("IK_COLLECT_LEFT", "IK_COLLECT_RIGHT" if overlap else "IK_RIGHT"),
                          ("IK_COLLECT_RIGHT", "RESPOND")):
            with m.State(name):
                with m.If(ik.o.valid):
                    go(nxt)

        with m.State("RESPOND"):
            m.d.comb += self.cmd.valid.eq(1)
            with m.If(self.cmd.ready):
                m.next = "IDLE"


def default_core() -> PushController:
    """The closed loop's controller (cosim/experiments/push_recovery/loop.py's defaults:
    3 inputs, ``norm_in`` (0.5 rad, 2 rad/s, 0.1 m), ``init_d`` 100, 32 fields, 64 states a
    step, the paper's constants, 100 Hz), the IK iterative (as the straight-walk
    controller's deployable core)."""
    return PushController(LwprConfig(n_in=3, init_d=100.0, norm_in=(0.5, 2.0, 0.1)))
