"""Film one episode of the training platform offscreen (``gaitcore render``).

The film shows the field with its grid and regions, the gantry, the rope and the robot from
the overview camera, with the gantry camera's own image (what the tracker sees) inset in a
corner and a caption giving the platform state, the episode time, the state s and phi.  It
covers one whole platform cycle: the robot walks from the start cell until it reaches the
target, the danger region or falls (operation), is lifted (end), carried back (return) and
lowered onto the start cell again (start).

Beside ``FILE.mp4`` it writes ``FILE.json``: the episode's outcome and every platform event.
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

from gaitcore.files import atomic_output, atomic_write_json, ensure_out_dir
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.sim.humanoid.env import StraightWalkEnv
from gaitcore.sim.offscreen import make_renderer
from gaitcore.sim.platform.scene import ROPE_GROUP

__all__ = ["film_episode", "caption", "POLICIES"]

POLICIES = ("straight", "random")


def caption(frame: np.ndarray, text: str) -> np.ndarray:
    """``frame`` with a dark band across its top holding ``text``."""
    from PIL import Image, ImageDraw  # Pillow comes with the optional plots extra (imageio)

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    draw.rectangle((0, 0, img.width, 18), fill=(20, 20, 20))
    draw.text((6, 3), text, fill=(240, 240, 240))
    return np.asarray(img)


def film_episode(out: str | os.PathLike, *, still: str | os.PathLike | None = None,
                 still_time: float = 5.0, seed: int = 0, policy: str = "straight",
                 instance=None, tracking: str = "ideal", size: tuple[int, int] = (640, 480),
                 fps: int = 30, max_strides: int = 60, carry_back: bool = True,
                 progress: bool = True) -> dict:
    """Film one episode to ``out`` (MP4); return its summary (also written as JSON).

    Parameters are those of the ``gaitcore render`` options; ``instance`` is a
    :class:`~gaitcore.sim.mechanism.RobotInstance` (default: part A's default robot).
    """
    import imageio.v2 as imageio  # the optional plots extra, needed only to film


    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {POLICIES}, got {policy!r}")
    width, height = size
    if not (160 <= width <= 1280 and 128 <= height <= 960 and width % 16 == 0
            and height % 16 == 0):
        raise ValueError(f"--size must be WxH with 160 <= W <= 1280 and 128 <= H <= 960, both "
                         f"multiples of 16 (for the video encoder), got {width}x{height}")
    if not 1 <= fps <= 120:
        raise ValueError(f"--fps must be in 1..120, got {fps}")
    if not still_time >= 0:
        raise ValueError(f"--still-time must be >= 0 s, got {still_time}")
    out = Path(out)
    if out.suffix.lower() != ".mp4":
        raise ValueError(f"--out must name an .mp4 file, got {out}")
    ensure_out_dir(out.parent if str(out.parent) else ".", "--out")
    if still is not None:
        ensure_out_dir(Path(still).parent if str(Path(still).parent) else ".", "--still")

    env = StraightWalkEnv(instance=instance, tracking=tracking, max_strides=max_strides,
                          render_mode="rgb_array", render_size=(height, width))
    model, data = env.model, env.data
    # The gantry camera's view, a quarter of the frame wide, in the lower right corner.
    inset_w = width // 4
    inset_h = inset_w * 3 // 4
    inset = make_renderer(model, inset_h, inset_w)
    inset_opt = mujoco.MjvOption()
    inset_opt.tendongroup[ROPE_GROUP] = 0
    # The film goes to a temporary file and replaces `out` only when whole.
    with atomic_output(out, ".mp4") as tmp:
        writer = imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7,
                                    macro_block_size=16)
        frame_dt = 1.0 / fps
        state = {"next": 0.0, "frames": 0, "still_saved": False, "phi": 0.0}
        rng = np.random.default_rng(seed)
        bar = tqdm(desc="render", unit="frame", disable=not progress, mininterval=2.0)

        def shoot():
            if data.time + 1e-9 < state["next"]:
                return
            state["next"] += frame_dt
            frame = env.render().copy()
            inset.update_scene(data, camera="gantry_cam", scene_option=inset_opt)
            small = inset.render()
            frame[height - inset_h - 4:height - 4, width - inset_w - 4:width - 4] = small
            p = env.platform
            s = env.field.nearest_state(*p.reading)
            text = (f"{p.state.value:9s}  t={p.elapsed:5.1f} s  s={s:2d}  "
                    f"phi={state['phi']:+.0f}  x={p.reading[0] * 100:5.1f} cm  "
                    f"y={p.reading[1] * 100:5.1f} cm")
            frame = caption(frame, text)
            writer.append_data(frame)
            if still is not None and not state["still_saved"] and p.elapsed >= still_time \
                    and p.state.value == "operation":
                imageio.imwrite(still, frame)
                state["still_saved"] = True
            state["frames"] += 1
            bar.update(1)

        try:
            env.on_tick = shoot
            obs, info = env.reset(seed=seed)
            shoot()
            strides = 0
            while True:
                action = 4 if policy == "straight" else int(rng.integers(len(ACTION_PHI)))
                state["phi"] = ACTION_PHI[action]
                obs, reward, terminated, truncated, info = env.step(action)
                strides += 1
                if terminated or truncated:
                    break
            outcome = {"end_reason": info["end_reason"] or "truncated", "reward": reward,
                       "strides": strides, "t": info["t"], "torso_xy": info["torso_xy"],
                       "state": info["state"]}
            if carry_back:
                env.carry_back()
            events = [{"time": e.time, "from": e.source.value if e.source else None,
                       "to": e.target.value, "reason": e.reason, "robot_xy": e.robot_xy,
                       "gantry_xyz": e.gantry_xyz} for e in env.platform.events]
        finally:
            writer.close()
            bar.close()
            inset.close()
            env.close()
    summary = {"video": str(out), "frames": state["frames"], "fps": fps,
               "seconds": state["frames"] / fps, "seed": seed, "policy": policy,
               "tracking": tracking, "still": str(still) if state["still_saved"] else None,
               "episode": outcome, "platform_events": events}
    atomic_write_json(out.with_suffix(".json"), summary)
    return summary
