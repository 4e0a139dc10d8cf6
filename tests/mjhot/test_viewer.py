"""`mjhot view` opens the dm_control viewer: driven here under Xvfb, with a screenshot to look at."""

import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

pytestmark = pytest.mark.viewer

VIEWER_SCRIPT = """
from mjhot.env import make_roam_env
from mjhot.walk import RandomWalk
from dm_control import viewer
env = make_roam_env(0, "small", max_steps=100000)
viewer.launch(env, policy=RandomWalk(0))
"""


@pytest.fixture
def xvfb():
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (scripts/test.sh installs it with apt-get)")
    display = f":{90 + os.getpid() % 9}"
    proc = subprocess.Popen(
        ["Xvfb", display, "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    time.sleep(1.0)
    yield display
    proc.terminate()
    proc.wait(5)


def test_viewer_runs_and_shows_the_house(xvfb, tmp_path):
    from PIL import ImageGrab

    env = dict(os.environ, DISPLAY=xvfb, MUJOCO_GL="glfw", MESA_SHADER_CACHE_DISABLE="true")
    env.pop("PYOPENGL_PLATFORM", None)
    log = open(tmp_path / "viewer.log", "w")
    viewer = subprocess.Popen([sys.executable, "-c", VIEWER_SCRIPT], env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        shot = None
        for _ in range(60):  # up to ~30 s for the window to draw the scene
            time.sleep(0.5)
            assert viewer.poll() is None, (tmp_path / "viewer.log").read_text()
            img = np.asarray(ImageGrab.grab(xdisplay=xvfb))
            if img.std() > 20:
                shot = img
                break
        assert shot is not None, "the viewer never drew a scene"
        ImageGrab.grab(xdisplay=xvfb).save(tmp_path / "viewer.png")
        assert (tmp_path / "viewer.png").stat().st_size > 10_000
    finally:
        viewer.terminate()
        viewer.wait(10)
