"""The H1 backend against the simulator bridge over DDS, on loopback only.

The runs take their intentions from the script (``--intention oracle``): these tests are about
the DDS path, and tests/test_dds_learned_intention_dining_demo.py runs the learned model over it.

Every test runs its processes in a private network namespace (``unshare -rn``, loopback up)
when the machine allows it, else on the plain loopback; the Cyclone config pins the interface
to ``lo`` with multicast off and 127.0.0.1 as the only peer, and the domains are not 0, so no
test sends traffic beyond this machine.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import textwrap
from functools import cache
from pathlib import Path

import pytest
from conftest import DDS_INSTALL, import_or_missing

import_or_missing("cyclonedds", DDS_INSTALL)

ROOT = Path(__file__).resolve().parent.parent
CLI = f"{sys.executable} -m rhino_bt.cli"


@cache
def _namespace_prefix() -> list[str]:
    """``unshare -rn`` when it works here (with ``ip`` to bring lo up), else nothing."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return []
    probe = subprocess.run(["unshare", "-rn", "ip", "link", "set", "lo", "up"], capture_output=True, check=False)
    return ["unshare", "-rn"] if probe.returncode == 0 else []


def _terminal_signals() -> None:
    # A pytest started in the background of a script inherits SIGINT ignored, and an ignored
    # signal stays ignored through bash and exec: the script's Ctrl-C would never arrive.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def isolated(script: str, timeout: float) -> subprocess.CompletedProcess[str]:
    """Run a bash script in a fresh network namespace (loopback up) when possible, with SIGINT
    as in a terminal."""
    prefix = _namespace_prefix()
    body = ("ip link set lo up\n" if prefix else "") + textwrap.dedent(script)
    return subprocess.run(
        [*prefix, "bash", "-c", body], capture_output=True, text=True, timeout=timeout, cwd=ROOT, check=False,
        preexec_fn=_terminal_signals,
    )


def start_bridge(domain: int, log: Path, extra: str = "") -> str:
    """Bash lines: start sim-bridge in the background and wait until it serves."""
    return f"""
    {CLI} sim-bridge --domain {domain} --iface lo {extra} > {log} 2>&1 &
    BRIDGE=$!
    for i in $(seq 200); do grep -q 'sim-bridge: ' {log} && break; sleep 0.1; done
    """


def stop_bridge() -> str:
    return "kill -TERM $BRIDGE 2>/dev/null; wait $BRIDGE\n"


SHORT = """\
scenario: {root}/scenarios/dining.yaml
duration_s: 10
timeline:
  - {{t: 1.0, intention: pointing_can, hold_s: 1.0}}
  - {{t: 3.0, hand_near_s: 1.0}}
expect:
  skills: [pick_can]
  results: {{pick_can: success}}
  final: {{left: empty, right: can}}
  refused: []
"""


@pytest.fixture
def short_script(tmp_path: Path) -> Path:
    path = tmp_path / "short.yaml"
    path.write_text(SHORT.format(root=ROOT), encoding="utf-8")
    return path


def test_short_script_passes_check_through_bridge_and_backend(tmp_path: Path, short_script: Path) -> None:
    out = tmp_path / "summary.json"
    result = isolated(
        start_bridge(11, tmp_path / "bridge.log", f"--script {short_script}")
        + f"""
    {CLI} tick {short_script} --robot h1 --iface lo --domain 11 --intention oracle --check --json {out}
    STATUS=$?
    """
        + stop_bridge()
        + "exit $STATUS\n",
        timeout=90,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "check: ok" in result.stdout
    summary = json.loads(out.read_text())
    # The simulated human's hand came inside 0.10 m: the safety guard saw the bridge's hand points.
    assert summary["paused_ticks"] > 0
    bridge = (tmp_path / "bridge.log").read_text()
    assert " 0 dropped for a bad CRC" in bridge, bridge
    assert "LowCmd sent" in result.stderr
    # The stand-in's bump turns the wrist, which has no DDS slot: one warning, once.
    assert result.stderr.count("wrist roll has no slot") == 1


def test_bridge_stopping_mid_run_makes_the_backend_hold_and_stop(tmp_path: Path, short_script: Path) -> None:
    result = isolated(
        # The bridge serves 8 s, the script lasts 10 s: the bridge goes away mid-run.
        start_bridge(12, tmp_path / "bridge.log", "--seconds 8")
        + f"""
    {CLI} tick {short_script} --robot h1 --iface lo --domain 12 --intention oracle --log {tmp_path}/ticks.jsonl
    STATUS=$?
    wait $BRIDGE
    exit $STATUS
    """,
        timeout=60,
    )
    assert result.returncode == 3, result.stdout + result.stderr
    assert "no LowState on rt/lowstate for" in result.stderr, result.stderr  # lost, not "not found"
    assert "Traceback" not in result.stderr
    counts = next(line for line in result.stderr.splitlines() if line.startswith("h1 over DDS:"))
    assert "0 hold(s) on a stale LowState" not in counts  # it held before it stopped
    ticks = (tmp_path / "ticks.jsonl").read_text().splitlines()
    assert 30 < len(ticks) < 30 * 10  # it ran, and stopped well before the script's end


def test_ctrl_c_holds_releases_and_exits_130(tmp_path: Path, short_script: Path) -> None:
    ticks = tmp_path / "ticks.jsonl"
    result = isolated(
        "set -m\n"  # job control: a background job keeps SIGINT, as in a terminal
        + start_bridge(18, tmp_path / "bridge.log")
        + f"""
    {CLI} tick {short_script} --robot h1 --iface lo --domain 18 --intention oracle --log {ticks} &
    TICK=$!
    for i in $(seq 300); do [ -s {ticks} ] && [ $(wc -l < {ticks}) -gt 30 ] && break; sleep 0.1; done
    kill -INT $TICK
    wait $TICK
    STATUS=$?
    """
        + stop_bridge()
        + "exit $STATUS\n",
        timeout=60,
    )
    assert result.returncode == 130, result.stdout + result.stderr
    assert "stopped by Ctrl-C" in result.stderr
    assert "ended by a hold, then a release to damping" in result.stderr
    assert "Traceback" not in result.stderr


def test_backend_refuses_to_start_without_a_robot(tmp_path: Path) -> None:
    result = isolated(
        f"{CLI} tick scenarios/dining.yaml --robot h1 --iface lo --domain 13 --intention oracle --seconds 5\n",
        timeout=60,
    )
    assert result.returncode == 3, result.stdout + result.stderr
    assert "no LowState on rt/lowstate within" in result.stderr
    assert "Nothing was sent" in result.stderr


def test_dry_run_reads_and_sends_nothing(tmp_path: Path) -> None:
    result = isolated(
        start_bridge(14, tmp_path / "bridge.log")
        + f"{CLI} tick scenarios/dining.yaml --robot h1 --iface lo --domain 14 --dry-run\nSTATUS=$?\n"
        + stop_bridge()
        + "exit $STATUS\n",
        timeout=60,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "15 right_elbow_joint" in result.stdout
    assert "dry run: nothing was sent" in result.stdout
    assert " 0 LowCmd applied" in (tmp_path / "bridge.log").read_text()


WATCHDOG = """
import json, time
import numpy as np
from rhino_bt.signals import Command
from rhino_bt.backends.h1_dds.backend import DdsSettings, H1DdsBackend
from rhino_bt.backends.h1_dds.dds import DdsNode
from rhino_bt.backends.h1_dds.messages import TOPIC_LOWCMD, LowCmd_
from rhino_bt.robots import h1

backend = H1DdsBackend(h1.H1, DdsSettings(domain=15, iface="lo"))
spy = DdsNode(15, "lo").reader(TOPIC_LOWCMD, LowCmd_)
time.sleep(0.5)
backend.connect()
measured = backend.read(0.0).robot.q.copy()
target = measured.copy()
target[h1.JOINT_NAMES.index("right_elbow_joint")] = 0.5
backend.write(Command(target))
time.sleep(0.03)
first = [c for c in spy.take(N=10) if hasattr(c, "motor_cmd")]
time.sleep(0.5)  # no write for 500 ms: the watchdog holds
during = [c for c in spy.take(N=100) if hasattr(c, "motor_cmd")]
holds = backend.counters.watchdog_holds
backend.close()
time.sleep(0.05)
last = [c for c in spy.take(N=100) if hasattr(c, "motor_cmd")]
elbow = h1.JOINT_NAMES.index("right_elbow_joint")
print(json.dumps({
    "first_elbow_q": first[0].motor_cmd[15].q, "measured_elbow_q": float(measured[elbow]),
    "holds": holds, "sent_during_stall": backend.counters.lowcmd_sent,
    "last_kp": last[-1].motor_cmd[15].kp, "last_kd": last[-1].motor_cmd[15].kd,
    "last_tau": last[-1].motor_cmd[15].tau,
}))
"""


def test_ramp_watchdog_and_release(tmp_path: Path) -> None:
    (tmp_path / "watchdog.py").write_text(WATCHDOG, encoding="utf-8")
    result = isolated(
        start_bridge(15, tmp_path / "bridge.log")
        + f"{sys.executable} {tmp_path}/watchdog.py\nSTATUS=$?\n"
        + stop_bridge()
        + "exit $STATUS\n",
        timeout=60,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    figures = json.loads(result.stdout.strip().splitlines()[-1])
    # Ramp: the first command is the measured pose, not the far target (0.5 rad).
    assert figures["first_elbow_q"] == pytest.approx(figures["measured_elbow_q"], abs=1e-3)
    # Watchdog: one hold, and commands kept coming while no write came (about 30 Hz for 0.4 s).
    assert figures["holds"] == 1
    assert figures["sent_during_stall"] >= 8
    # Release: the last command is damping only.
    assert figures["last_kp"] == 0.0
    assert figures["last_kd"] > 0.0
    assert figures["last_tau"] == 0.0


GRAVITY = """
import json, time
import numpy as np
from rhino_bt.signals import Command
from rhino_bt.backends.h1_dds.backend import DdsSettings, H1DdsBackend
from rhino_bt.robots import h1

errors = {}
for ff in (True, False):
    backend = H1DdsBackend(h1.H1, DdsSettings(domain=17, iface="lo", ramp_s=1.0, gravity_ff=ff))
    backend.connect()
    target = h1.idle_pose({})
    target[h1.JOINT_NAMES.index("right_shoulder_roll_joint")] = -0.6
    target[h1.JOINT_NAMES.index("left_shoulder_roll_joint")] = 0.6
    for _ in range(75):
        backend.write(Command(target))
        time.sleep(1 / 30)
    q = backend.read(0.0).robot.q
    arms = [h1.JOINT_NAMES.index(n) for n in h1.DDS_ARM_MOTORS]
    errors[str(ff)] = float(np.abs(q[arms] - target[arms]).max())
    backend.close()
print(json.dumps(errors))
"""


def test_gravity_feed_forward_holds_raised_arms(tmp_path: Path) -> None:
    (tmp_path / "gravity.py").write_text(GRAVITY, encoding="utf-8")
    result = isolated(
        start_bridge(17, tmp_path / "bridge.log")
        + f"{sys.executable} {tmp_path}/gravity.py\nSTATUS=$?\n"
        + stop_bridge()
        + "exit $STATUS\n",
        timeout=60,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    errors = json.loads(result.stdout.strip().splitlines()[-1])
    # The bridge's arms carry their own weight: the feed-forward holds them, kp alone lets them sag.
    assert errors["True"] < 0.005
    assert errors["False"] > 0.01


@pytest.mark.slow
def test_dining_demo_passes_check_through_dds(tmp_path: Path) -> None:
    demo = ROOT / "scenarios" / "scripts" / "dining_demo.yaml"
    result = isolated(
        start_bridge(16, tmp_path / "bridge.log", f"--script {demo}")
        + f"{CLI} tick {demo} --robot h1 --iface lo --domain 16 --intention oracle --check\nSTATUS=$?\n"
        + stop_bridge()
        + "exit $STATUS\n",
        timeout=400,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "check: ok" in result.stdout
