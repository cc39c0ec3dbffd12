import json
import os
import signal
import subprocess
import sys

import pytest

SCRIPT = os.path.join(os.path.dirname(__file__), "resume_script.py")


def _run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True, timeout=300)


@pytest.mark.slow
@pytest.mark.parametrize("recipe", ["gat", "gn_q_range"])
def test_sigkill_then_resume_matches_uninterrupted(tmp_path, recipe):
    full = _run("--ckpt", str(tmp_path / "full"), "--recipe", recipe)
    assert full.returncode == 0, full.stderr[-2000:]
    killed = _run("--ckpt", str(tmp_path / "killed"), "--kill-at", "3", "--recipe", recipe)
    assert killed.returncode == -signal.SIGKILL
    assert list((tmp_path / "killed" / "rotation").iterdir())  # epochs 1-2 were checkpointed
    resumed = _run("--ckpt", str(tmp_path / "killed"), "--recipe", recipe)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    a, b = json.loads(full.stdout.strip().splitlines()[-1]), json.loads(resumed.stdout.strip().splitlines()[-1])
    assert a["epoch"] == b["epoch"] == 5
    assert a["start"] == 0 and b["start"] == 2  # the resumed run really continued from epoch 2
    assert a["val"] == b["val"] and a["best"] == b["best"]
    assert a["params"] == pytest.approx(b["params"], abs=1e-6)
    # the wall time of the killed process up to its last checkpoint carries over
    assert a["earlier_s"] == 0 and b["earlier_s"] > 0 and b["complete"]
