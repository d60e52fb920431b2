"""A film of one push: the closed loop rerun with frames taken around a push's hit."""

from __future__ import annotations

from pathlib import Path

from gaitcore.files import atomic_output
from gaitcore.sim.offscreen import make_renderer

from .loop import LoopConfig, run_balance

__all__ = ["film_push"]


def film_push(out: Path, config: LoopConfig, seed: int = 0, *, push: int = 1,
              before_s: float = 0.5, after_s: float = 2.0, size=(240, 320),
              fps: int = 25) -> dict:
    """Rerun ``config`` for ``seed`` and film from ``before_s`` before push ``push``'s hit
    to ``after_s`` after it, from the side, into ``out`` (MP4, written atomically)."""
    import imageio.v2 as imageio  # the optional plots extra, needed only to film

    if not 0 <= push < len(config.push_times):
        raise ValueError(f"push must be in 0..{len(config.push_times) - 1}, got {push}")
    out = Path(out)
    h = config.push_times[push]
    t0, t1 = h - before_s, min(h + after_s, config.duration)
    height, width = size
    state = {"renderer": None, "next": t0, "frames": 0}

    def shoot(model, data, t):
        if not (t0 <= t < t1) or t + 1e-9 < state["next"]:
            return
        if state["renderer"] is None:
            state["renderer"] = make_renderer(model, height, width)
        state["next"] += 1.0 / fps
        r = state["renderer"]
        r.update_scene(data, camera="side")
        writer.append_data(r.render())
        state["frames"] += 1

    # The film goes to a temporary file and replaces `out` only when whole.
    with atomic_output(out, ".mp4") as tmp:
        writer = imageio.get_writer(tmp, fps=fps, codec="libx264", quality=5,
                                    macro_block_size=16)
        try:
            run_balance(config, seed, on_tick=shoot, keep_maps=False)
        finally:
            writer.close()
            if state["renderer"] is not None:
                state["renderer"].close()
    return {"file": out.name, "frames": state["frames"], "from_s": t0, "to_s": t1,
            "seed": seed, "push": push}
