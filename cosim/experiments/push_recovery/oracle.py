"""What the robot can do at all: an oracle search over the strides of the steps after a push.

Not learning: for one push (size, and the hit's phase within the step) the closed loop of
:func:`~gaitcore.cosim.experiments.push_recovery.loop.run_balance` is run with a scripted
balance function that answers stride 0 (walking in place) up to the hit, the given strides
at the first ``len(strides)`` steps that start after the hit, then 0 again (back to
stepping in place).  A sequence survives when the robot has not fallen ``hold_s`` after
the hit.  The search is depth first over a grid of strides and prunes on the fall time: a
fall before step ``k`` starts makes the strides of steps ``k`` on irrelevant, so one run
stands for all the sequences that share its prefix.

The gait is a clock until the first fall (no step-timing feedback), so the steps start
every ``ticks_gait`` control ticks from the walk's start (:func:`step_starts`).

With the float gait's mid-swing re-plan (``LoopConfig.replan``, ``search(...,
replan_delay=d)``) a sequence has one stride more, first: the stride the running step (the
one the hit falls in) is re-planned to ``d`` control ticks after the hit
(:class:`ScriptedReplan`); its first entry 0 is the run without a re-plan.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from gaitcore.golden.balance import BalanceLearner, gradient

from gaitcore.golden.push_controller import starts_step

from .loop import LoopConfig, make_controller, run_balance

__all__ = ["ScriptedStrides", "ScriptedReplan", "Trial", "step_starts", "hit_time", "try_strides", "search"]


def step_starts(config: LoopConfig, t_end: float) -> list[float]:
    """Run times at which the in-place gait latches a stride, up to ``t_end`` (s)."""
    gp = config.gait()
    return [k * gp.ticks_gait * gp.dt for k in range(int(t_end / (gp.ticks_gait * gp.dt)) + 1)]


def hit_time(config: LoopConfig, phase: float, after: float = 2.0) -> float:
    """The hit at ``phase`` in [0, 1) of the first step that starts at or after ``after`` s,
    on a control tick."""
    gp = config.gait()
    step = gp.ticks_gait
    k0 = math.ceil(after / (step * gp.dt) - 1e-9)
    return round((k0 * step + phase * step)) * gp.dt


class ScriptedStrides(BalanceLearner):
    """A balance function that answers ``strides[j]`` at the ``j``-th step starting after
    ``hit`` s (0 elsewhere) and learns nothing.  It counts its queries: the loop asks once a
    control tick, so the ``n``-th query is at run time ``(n - 1) dt`` until the first fall."""

    def __init__(self, config: LoopConfig, hit: float, strides):
        super().__init__(config.lwpr(), config.balance())
        gp = config.gait()
        self.dt, self.step = gp.dt, gp.ticks_gait
        self.hit_tick = round(hit / gp.dt)
        self.strides = tuple(float(s) for s in strides)
        self.calls = 0

    def activation(self, x) -> float:
        self.step_states.append(tuple(float(v) for v in x))
        tick, self.calls = self.calls, self.calls + 1
        if tick % self.step or tick <= self.hit_tick:
            return 0.0
        # j = 0: the first step starting after the hit.
        j = tick // self.step - self.hit_tick // self.step - 1
        return self.strides[j] if 0 <= j < len(self.strides) else 0.0

    def end_step(self, theta_end, step_size, step_cmd, fallen):
        self.step_states = []
        return gradient(theta_end, step_size, step_cmd, self.params), []


class ScriptedReplan(ScriptedStrides):
    """For the mid-swing re-plan (``LoopConfig.replan``): answers 0 up to ``delay`` ticks
    after the hit, then ``strides[0]`` to the end of the step the hit falls in (the re-plan
    of that step, at the first of those ticks), ``strides[j]`` through the ``j``-th step
    starting after the hit, then 0.  Every answer is held through its step: with the
    re-plan on, an answer that differs from the running stride re-plans the step.  The
    steps are counted from the gait (``controller``, set before the run: a cut step moves
    the later ones), up to the first fall."""

    def __init__(self, config: LoopConfig, hit: float, strides, delay: int = 1):
        super().__init__(config, hit, strides)
        if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
            raise ValueError(f"delay must be an integer >= 0 (ticks), got {delay!r}")
        self.delay = delay
        self.controller = None
        self.j = 0              # steps started after the hit

    def activation(self, x) -> float:
        self.step_states.append(tuple(float(v) for v in x))
        tick, self.calls = self.calls, self.calls + 1
        if tick > self.hit_tick and starts_step(self.controller.gait):
            self.j += 1         # this tick starts a step (the query comes before it)
        if tick < self.hit_tick + self.delay:
            return 0.0
        j = self.j
        return self.strides[j] if 0 <= j < len(self.strides) else 0.0


@dataclass(frozen=True)
class Trial:
    """One scripted run: the strides tried, whether it stood ``hold_s`` after the hit, the
    fall time (s after the hit), the impulse delivered (x, N s) and the strides realised
    (latched) at the steps after the hit."""
    strides: tuple[float, ...]
    survived: bool
    fall_after_s: float | None
    impulse_ns: float
    latched: tuple[float, ...]
    replans: tuple[tuple[float, float], ...] = ()   # (s after the hit, new stride)


def try_strides(config: LoopConfig, hit: float, strides, seed: int = 0,
                hold_s: float = 3.0, replan_delay: int | None = None) -> Trial:
    """Run ``config`` (its pushes replaced by one at ``hit``) with :class:`ScriptedStrides`,
    or with :class:`ScriptedReplan` (``replan_delay`` ticks; ``config.replan`` must be
    set) when ``replan_delay`` is given."""
    cfg = dataclasses.replace(config, learn=True, push_times=(hit,),
                              duration=hit + hold_s)
    if replan_delay is None:
        learner = ScriptedStrides(cfg, hit, strides)
    else:
        if cfg.replan is None:
            raise ValueError("replan_delay needs a config with replan set")
        learner = ScriptedReplan(cfg, hit, strides, replan_delay)
    ctl = make_controller(cfg, learner)
    learner.controller = ctl
    run = run_balance(cfg, seed, controller=ctl, keep_maps=False)
    fall = next((f - hit for f in run.falls if f >= hit), None)
    early = [f for f in run.falls if f < hit]
    n_after = len(strides) - (replan_delay is not None)
    latched = tuple(s.stride for s in run.steps if s.t_start > hit)[:n_after]
    dt = cfg.gait().dt
    replans = tuple((round(n * dt - hit, 6), new) for n, _, _, new in
                    getattr(run.controller, "replans", ()))
    return Trial(tuple(strides), not run.falls and not early, fall, run.impulses[0][0],
                 latched, replans)


def search(config: LoopConfig, hit: float, grid, depth: int = 3, seed: int = 0,
           hold_s: float = 3.0, stop_at_first: bool = False,
           replan_delay: int | None = None) -> list[Trial]:
    """Depth-first search over ``grid`` strides at the ``depth`` steps after the hit; a run
    whose fall comes before step ``k`` starts stands for every sequence sharing its first
    ``k`` strides.  Returns every run made (survivors have ``survived``).

    ``replan_delay`` (ticks; ``config.replan`` set): the sequences' first stride is the
    re-plan of the running step ``replan_delay`` ticks after the hit (:class:`
    ScriptedReplan`), then ``depth - 1`` steps after the hit."""
    gp = config.gait()
    step_s = gp.ticks_gait * gp.dt
    first = (math.floor(hit / step_s + 1e-9) + 1) * step_s    # the first step after the hit
    if replan_delay is not None:
        if config.replan_ticks is not None:
            # a cut step: the first step after the hit starts replan_ticks after the
            # re-plan's last sample, if sooner
            first = min(first, (round(hit / gp.dt) + replan_delay - 1
                                + config.replan_ticks) * gp.dt)
        # the sequence's entry k >= 1 is the k-th step after the hit: it starts at
        # first + (k - 1) step_s, i.e. entry k opens at first - step_s + k step_s
        first -= step_s
    trials: list[Trial] = []

    def go(prefix: tuple[float, ...]) -> bool:
        for s in grid:
            if prefix and s == 0.0:
                continue            # the parent's own run (its open strides are 0)
            seq = prefix + (s,) + (0.0,) * (depth - len(prefix) - 1)
            tr = try_strides(config, hit, seq, seed, hold_s, replan_delay)
            trials.append(tr)
            if tr.survived and stop_at_first:
                return True
            k = len(prefix) + 1          # the next step whose stride is still open
            if (not tr.survived and k < depth and tr.fall_after_s is not None
                    and hit + tr.fall_after_s > first + k * step_s):
                if go(prefix + (s,)) and stop_at_first:
                    return True
        return False

    go(())
    return trials
