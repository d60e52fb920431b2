"""Shared by the kill tests: start a training run and ``kill -9`` it strictly mid-run."""

import signal
import subprocess
import time

from gaitcore.cosim.experiments import runfolder


def kill_after_first_episode(cmd: list[str], out, timeout_s: float) -> None:
    """Run ``cmd`` (a ``gaitcore train`` into ``out``), wait until its checkpoint holds an
    episode, and kill it with SIGKILL; fail if the run ended first."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + timeout_s
    done = 0
    while time.time() < deadline and proc.poll() is None and done < 1:
        if runfolder.has_checkpoint(out):
            done = runfolder.load_checkpoint(out)[0]["episodes_done"]
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be killed mid-run"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
