"""gaitcore/StraightWalk-v0 with the tools users bring: Gymnasium's registry and checker,
Stable-Baselines3 (check_env, SubprocVecEnv), and Triton and torch in the same process as a
headless frame.

Every run with SB3, torch or Triton is a child process of its own, started headless (no
MUJOCO_GL, no display), as on CI: Triton never enters the pytest process.
"""

import importlib.util
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from gaitcore.cosim.verify.simulators import in_ci

HEADLESS_ENV = {k: v for k, v in os.environ.items()
                if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}


def require(*modules: str) -> None:
    """Skip when one of ``modules`` is not installed; under CI=true, fail naming it (the
    dev extra installs them all)."""
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        message = f"{', '.join(missing)} not installed (pip install -e '.[dev]')"
        if in_ci():
            pytest.fail(message)
        pytest.skip(message)


def run_script(source: str, tmp_path, env=None, timeout: float = 600.0) -> str:
    """Run ``source`` as a script in a fresh interpreter; return its stdout, failing the test
    (with the exit code and both streams) unless it exits 0."""
    script = tmp_path / "script.py"
    script.write_text(textwrap.dedent(source))
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          env=HEADLESS_ENV if env is None else env, cwd=tmp_path,
                          timeout=timeout)
    assert proc.returncode == 0, (f"exit {proc.returncode}\nstdout:\n{proc.stdout}\n"
                                  f"stderr:\n{proc.stderr[-4000:]}")
    return proc.stdout


def test_import_gaitcore_registers_the_env_and_loads_no_mujoco(tmp_path):
    out = run_script("""
        import sys
        import gymnasium as gym
        import gaitcore
        gym.register_envs(gaitcore)
        assert "mujoco" not in sys.modules, "import gaitcore loaded mujoco"
        print(sorted(i for i in gym.registry if i.startswith("gaitcore/")))
        env = gym.make("gaitcore/StraightWalk-v0")
        print(type(env.unwrapped).__name__, env.observation_space, env.action_space)
        env.close()
    """, tmp_path)
    ids, made = out.splitlines()
    assert ids == "['gaitcore/HexapodLegs-v0', 'gaitcore/StraightWalk-v0']"
    assert made == "StraightWalkEnv Discrete(60) Discrete(9)"


def test_module_id_form_imports_gaitcore_and_passes_gymnasium_env_checker(tmp_path):
    out = run_script("""
        import sys
        import gymnasium as gym
        from gymnasium.utils.env_checker import check_env
        assert "gaitcore" not in sys.modules
        env = gym.make("gaitcore:gaitcore/StraightWalk-v0", render_mode="rgb_array",
                       render_size=(96, 128))
        check_env(env.unwrapped)
        frame = env.unwrapped.render()
        print(frame.shape, frame.dtype, int(frame.std() > 5))
        env.close()
    """, tmp_path)
    assert out.strip() == "(96, 128, 3) uint8 1"


def test_sb3_check_env(tmp_path):
    require("stable_baselines3")
    out = run_script("""
        import warnings
        import gymnasium as gym
        import gaitcore
        from stable_baselines3.common.env_checker import check_env
        warnings.simplefilter("error")      # SB3 reports what it dislikes as warnings
        env = gym.make("gaitcore/StraightWalk-v0")
        check_env(env.unwrapped, warn=True)
        env.close()
        print("checked")
    """, tmp_path)
    assert out.strip() == "checked"


STEP_VEC = """
    import json
    import numpy as np
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    def main():
        vec = make_vec_env({env_id!r}, n_envs=2, vec_env_cls=SubprocVecEnv, seed=3)
        try:
            print(json.dumps(vec.reset().tolist()))
            for _ in range(3):
                obs, reward, done, info = vec.step(np.array([4, 4]))
                print(json.dumps([obs.tolist(), reward.tolist(), done.tolist(),
                                  [i["t"] for i in info]]))
        finally:
            vec.close()

    if __name__ == "__main__":
        main()
"""


@pytest.mark.parametrize("env_id, top", [
    # A script that imports gaitcore at its top: the workers re-import it and so gaitcore.
    ("gaitcore/StraightWalk-v0", "import gaitcore\n"),
    # The module:id form: the workers import gaitcore through Gymnasium, from anywhere.
    ("gaitcore:gaitcore/StraightWalk-v0", ""),
], ids=["id-in-a-script-importing-gaitcore", "module-id"])
def test_sb3_subproc_vec_env_resets_and_steps(tmp_path, env_id, top):
    require("stable_baselines3")
    lines = run_script(top + textwrap.dedent(STEP_VEC.format(env_id=env_id)),
                       tmp_path).splitlines()
    assert json.loads(lines[0]) == [24, 24]       # both start in state 25, the start cell
    steps = [json.loads(line) for line in lines[1:]]
    assert len(steps) == 3
    for obs, reward, done, _ in steps:
        assert all(0 <= o < 60 for o in obs) and reward == [0.0, 0.0]
        assert done == [False, False]
    # Each worker walks its own episode on, stride after stride.
    ts = [t for *_, t in steps]
    assert all(b[i] > a[i] for a, b in zip(ts, ts[1:]) for i in range(2))


def test_triton_and_torch_beside_a_headless_frame(tmp_path):
    """The crash of the issue: Mesa's OpenGL and Triton in one process.  Here gaitcore is
    imported, the environment made, Triton and torch imported, the env stepped and a frame
    rendered headless; then torch compiles a function (Triton's and Mesa's LLVM both live)."""
    require("triton", "torch")
    out = run_script("""
        import gymnasium as gym
        import gaitcore
        env = gym.make("gaitcore/StraightWalk-v0", render_mode="rgb_array",
                       render_size=(96, 128))
        import triton
        import torch
        env.reset(seed=0)
        env.step(4)
        frame = env.render()
        assert frame.shape == (96, 128, 3) and frame.std() > 5, frame.std()
        twice = torch.compile(lambda x: (2 * x).sum())
        print(type(env.unwrapped._renderer).__name__, float(twice(torch.ones(4))))
        env.step(4)
        assert env.render().std() > 5
        env.close()
    """, tmp_path)
    assert out.strip() == "ProcessRenderer 8.0"


def test_headless_frame_equals_mujoco_renderer_on_osmesa(tmp_path, monkeypatch):
    """The child process's frames are MuJoCo's own: bit for bit what mujoco.Renderer draws
    in a process started with MUJOCO_GL=osmesa, for the gantry camera and for the overview
    with a scene option (the rope's tendon group shown, the body frames drawn)."""
    reference = tmp_path / "reference.npz"
    run_script(f"""
        import numpy as np, mujoco
        from gaitcore.sim.humanoid.env import StraightWalkEnv
        from gaitcore.sim.platform.scene import ROPE_GROUP
        env = StraightWalkEnv()
        env.reset(seed=1)
        env.step(4)
        r = mujoco.Renderer(env.model, 96, 128)
        opt = mujoco.MjvOption()
        opt.tendongroup[ROPE_GROUP] = 1
        opt.frame = mujoco.mjtFrame.mjFRAME_BODY
        r.update_scene(env.data, camera="gantry_cam")
        a = r.render()
        r.update_scene(env.data, camera="overview", scene_option=opt)
        b = r.render()
        np.savez({str(reference)!r}, gantry=a, overview=b, qpos=env.data.qpos)
        r.close()
        assert mujoco.GLContext.__module__ == "mujoco.osmesa"
    """, tmp_path, env=dict(HEADLESS_ENV, MUJOCO_GL="osmesa"))
    for k in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(k, raising=False)
    import mujoco

    from gaitcore.sim.humanoid.env import StraightWalkEnv
    from gaitcore.sim.offscreen import ProcessRenderer, make_renderer
    from gaitcore.sim.platform.scene import ROPE_GROUP

    ref = np.load(reference)
    env = StraightWalkEnv()
    env.reset(seed=1)
    env.step(4)
    np.testing.assert_array_equal(env.data.qpos, ref["qpos"])
    r = make_renderer(env.model, 96, 128)
    try:
        assert isinstance(r, ProcessRenderer)
        opt = mujoco.MjvOption()
        opt.tendongroup[ROPE_GROUP] = 1
        opt.frame = mujoco.mjtFrame.mjFRAME_BODY
        r.update_scene(env.data, camera="gantry_cam")
        np.testing.assert_array_equal(r.render(), ref["gantry"])
        r.update_scene(env.data, camera="overview", scene_option=opt)
        np.testing.assert_array_equal(r.render(), ref["overview"])
        r.update_scene(env.data, camera="overview")        # the option made a difference
        assert np.abs(r.render().astype(int) - ref["overview"]).sum() > 1000
    finally:
        r.close()
        env.close()


def test_a_user_set_mujoco_gl_renders_in_process(tmp_path):
    out = run_script("""
        import gymnasium as gym
        import mujoco
        import gaitcore
        env = gym.make("gaitcore/StraightWalk-v0", render_mode="rgb_array",
                       render_size=(96, 128))
        env.reset(seed=0)
        frame = env.render()
        r = env.unwrapped._renderer
        print(type(r).__name__, mujoco.GLContext.__module__, int(frame.std() > 5))
        env.close()
    """, tmp_path, env=dict(HEADLESS_ENV, MUJOCO_GL="osmesa"))
    assert out.split() == ["Renderer", "mujoco.osmesa", "1"]


@pytest.mark.parametrize("environ, expected", [
    ({}, False),
    ({"MUJOCO_GL": "egl"}, True),
    ({"MUJOCO_GL": "osmesa", "DISPLAY": ":1"}, True),
    ({"MUJOCO_GL": ""}, False),
    ({"DISPLAY": ":0"}, True),
    ({"WAYLAND_DISPLAY": "wayland-0"}, True),
])
def test_in_process_gl_only_with_a_chosen_backend_or_a_display(environ, expected):
    from gaitcore.sim.offscreen import in_process_gl
    assert in_process_gl(environ) is expected


def test_process_renderer_errors_name_their_cause():
    import mujoco

    from gaitcore.sim.offscreen import ProcessRenderer

    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><light pos='0 0 2'/><geom size='.3'/></worldbody></mujoco>")
    with pytest.raises(ValueError, match="width"):
        ProcessRenderer(model, 64, 0)
    with pytest.raises(ValueError, match="framebuffer width"):   # mujoco's own, from the child
        ProcessRenderer(model, 64, 4096)
    r = ProcessRenderer(model, 32, 32)
    with pytest.raises(RuntimeError, match="update_scene"):
        r.render()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    r.update_scene(data)
    assert r.render().std() > 5
    r._proc.kill()                          # the child dies: the next frame says so
    r._proc.wait()
    with pytest.raises(RuntimeError, match="MUJOCO_GL=osmesa.*ended with code -9"):
        r.render()
    with pytest.raises(RuntimeError, match="closed"):
        r.render()


@pytest.mark.parametrize("ci, outcome", [("true", pytest.fail.Exception),
                                         ("", pytest.skip.Exception)])
def test_a_missing_tool_fails_under_ci_and_skips_elsewhere(monkeypatch, ci, outcome):
    monkeypatch.setenv("CI", ci)
    with pytest.raises(outcome, match="no_such_tool_x not installed"):
        require("json", "no_such_tool_x")
