"""Offscreen frames of a MuJoCo model, their OpenGL backend chosen when a frame is asked for.

MuJoCo's Python package binds its OpenGL backend once, when ``mujoco`` is first imported
(``mujoco.rendering.classic.gl_context`` reads ``MUJOCO_GL``; unset, it takes GLFW, which
needs a display).  gaitcore sets ``MUJOCO_GL`` nowhere; :func:`make_renderer` chooses for each
renderer it makes:

* the user set ``MUJOCO_GL``, or there is a display (``DISPLAY`` or ``WAYLAND_DISPLAY``):
  :class:`mujoco.Renderer` in this process, on the backend mujoco bound;
* otherwise (headless): :class:`ProcessRenderer`, the same calls served by a child process of
  its own that renders with ``MUJOCO_GL=osmesa``.  Mesa's software OpenGL (OSMesa, and EGL
  on llvmpipe) brings its own LLVM; in one process with Triton (torch's compiler, another
  LLVM) it crashes the process, whichever is loaded first once a frame has been rendered
  (``tests/test_gym_tools.py``; docs/platform.md).  The child imports mujoco and numpy only.

Both renderers take the same three calls, as gaitcore uses them: ``update_scene(data,
camera=..., scene_option=...)``, ``render()`` (an ``(height, width, 3)`` uint8 image) and
``close()``.

``python -m gaitcore.sim.offscreen`` is the child's side; it is not a command of its own.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import tempfile
import weakref

import mujoco
import numpy as np

__all__ = ["HEADLESS_GL", "in_process_gl", "make_renderer", "ProcessRenderer"]

# The backend of the child process: the OSMesa library is the one scripts/ensure-tools.sh
# installs (libosmesa6).
HEADLESS_GL = "osmesa"

_STOP_SECONDS = 10.0


def in_process_gl(environ=None) -> bool:
    """True when frames may be rendered in this process: the user chose ``MUJOCO_GL``, or
    there is a display for MuJoCo's default (GLFW)."""
    environ = os.environ if environ is None else environ
    return any(environ.get(k) for k in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY"))


def make_renderer(model: mujoco.MjModel, height: int, width: int):
    """A renderer of ``model``'s frames of ``height`` x ``width`` pixels: in this process
    where :func:`in_process_gl`, else a :class:`ProcessRenderer`."""
    if in_process_gl():
        return mujoco.Renderer(model, height, width)
    return ProcessRenderer(model, height, width)


def _option_fields(option: mujoco.MjvOption) -> dict:
    """Every field of ``option`` (an MjvOption does not pickle)."""
    fields = {}
    for k in dir(option):
        v = getattr(option, k)
        if not k.startswith("_") and not callable(v):
            fields[k] = np.array(v) if isinstance(v, np.ndarray) else v
    return fields


def _stop(proc: subprocess.Popen, log) -> None:
    """End the child: close its input (it exits at the end of it), then wait; kill if it
    hangs."""
    try:
        if proc.stdin is not None:
            proc.stdin.close()
    except OSError:
        pass
    try:
        proc.wait(timeout=_STOP_SECONDS)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    if proc.stdout is not None:
        proc.stdout.close()
    log.close()


class ProcessRenderer:
    """:class:`mujoco.Renderer`'s calls, served by a child process rendering on
    :data:`HEADLESS_GL`.

    Parameters
    ----------
    model : mujoco.MjModel
        The model, sent to the child once (it must not change afterwards).
    height, width : int
        Frame size in pixels, at most the model's offscreen buffer (``visual/global``
        ``offheight``/``offwidth``), as for :class:`mujoco.Renderer`.
    """

    def __init__(self, model: mujoco.MjModel, height: int = 240, width: int = 320):
        for name, v in (("height", height), ("width", width)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be a positive integer of pixels, got {v!r}")
        self.height, self.width = height, width
        self._scene = None
        env = dict(os.environ, MUJOCO_GL=HEADLESS_GL, PYOPENGL_PLATFORM=HEADLESS_GL)
        self._log = tempfile.TemporaryFile()
        self._proc = subprocess.Popen([sys.executable, "-m", __name__], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, stderr=self._log, env=env)
        self._stopper = weakref.finalize(self, _stop, self._proc, self._log)
        try:
            self._call(("open", model, height, width))
        except BaseException:
            self.close()
            raise

    def update_scene(self, data: mujoco.MjData, camera: int | str = -1,
                     scene_option: mujoco.MjvOption | None = None) -> None:
        """Take ``data``'s state and the camera (name or id; -1, the free camera) for the
        next :meth:`render`."""
        if not isinstance(camera, (int, str)):
            raise TypeError(f"camera must be a camera's name or id, got {type(camera).__name__}")
        # The whole MjData goes (it pickles; 0.57 MB for the training scene): the frame shows
        # exactly what mujoco.Renderer would, positions from the last mj_step included.
        state = pickle.dumps(data, protocol=pickle.HIGHEST_PROTOCOL)
        option = None if scene_option is None else _option_fields(scene_option)
        self._scene = (state, camera, option)

    def render(self) -> np.ndarray:
        """The frame of the last :meth:`update_scene`, ``(height, width, 3)`` uint8."""
        if self._scene is None:
            raise RuntimeError("render() before update_scene(): no scene to render")
        return self._call(("render", *self._scene))

    def close(self) -> None:
        """End the child process (also done when the renderer is collected)."""
        self._stopper()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _call(self, message):
        if not self._stopper.alive:
            raise RuntimeError("the renderer is closed")
        try:
            pickle.dump(message, self._proc.stdin, protocol=pickle.HIGHEST_PROTOCOL)
            self._proc.stdin.flush()
            kind, value = pickle.load(self._proc.stdout)
        except (OSError, EOFError, pickle.UnpicklingError):
            if self._proc.poll() is None:       # alive but out of step: end it
                self._proc.kill()
            self._proc.wait()
            self._log.seek(0)
            tail = self._log.read()[-2000:].decode(errors="replace").strip()
            self.close()
            raise RuntimeError(f"the offscreen renderer's process (MUJOCO_GL={HEADLESS_GL}) "
                               f"ended with code {self._proc.returncode}: "
                               f"{tail or 'no message'}") from None
        if kind == "error":
            raise value
        return value


def _serve() -> None:
    """The child's side: answer ``open`` and ``render`` messages on stdin until it ends."""
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)           # stray prints from native code go to stderr, not into the frames
    inp = sys.stdin.buffer
    renderer = None
    while True:
        try:
            message = pickle.load(inp)
        except EOFError:
            break
        try:
            if message[0] == "open":
                _, model, height, width = message
                renderer = mujoco.Renderer(model, height, width)
                reply = None
            else:
                _, state, camera, fields = message
                option = None
                if fields is not None:
                    option = mujoco.MjvOption()
                    for k, v in fields.items():
                        if isinstance(v, np.ndarray):
                            getattr(option, k)[...] = v
                        else:
                            setattr(option, k, v)
                renderer.update_scene(pickle.loads(state), camera=camera, scene_option=option)
                reply = renderer.render()
            answer = ("ok", reply)
        except Exception as exc:  # sent back and raised in the parent
            answer = ("error", exc)
        try:
            blob = pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:
            blob = pickle.dumps(("error", RuntimeError(repr(answer[1]))))
        out.write(blob)
        out.flush()
    if renderer is not None:
        renderer.close()


if __name__ == "__main__":
    _serve()
