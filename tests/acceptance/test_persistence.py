"""Persistence over real sockets: a value confirmed to a ground station is already on
disk (the daemon SIGKILLed the instant the confirmation arrives, then the file read),
temporary files of interrupted writes are swept at start, a state directory that cannot
be written stops the daemon at start with its name, and a parameter change that would
make the stored mission fail its check (and be dropped at the next start) is refused.

The long form, hundreds of kills across parameter sets and mission uploads, is
`python3 tests/soak/kill_loop.py` (docs/safety.md); here a few of each run in CI."""

import json
import signal
import struct
import subprocess

from conftest import binary, write_config
from missions import ORIGIN, download, upload

KILLS = 6


def f32(v):
    return struct.unpack("<f", struct.pack("<f", v))[0]


def test_confirmed_values_survive_a_sigkill_at_the_confirmation(stack, tmp_path):
    state = tmp_path / "kept"
    for k in range(KILLS):
        _, ap, gcs = stack(state_dir=state)
        if k % 2 == 0:
            value = 0.2 + 0.01 * k
            answer = gcs.set_param("REF_VEL_XY", value)
            ap.signal(signal.SIGKILL)  # the instant PARAM_VALUE is here
            assert answer.param_value == f32(value)
            ap.proc.wait(timeout=10)
            stored = json.loads((state / "params.json").read_text())
            assert stored["REF_VEL_XY"] == f32(value), (k, stored["REF_VEL_XY"])
        else:
            wp = dict(frame=3, command=16, current=0, autocontinue=1, params=[0.0] * 4,
                      x=round(ORIGIN[0] * 1e7) + 100 * k, y=round(ORIGIN[1] * 1e7), z=-0.5)
            ack = upload(gcs, [wp])
            ap.signal(signal.SIGKILL)  # the instant MISSION_ACK is here
            assert ack.type == 0, ack  # MAV_MISSION_ACCEPTED
            ap.proc.wait(timeout=10)
            stored = json.loads((state / "mission.json").read_text())
            assert [i["x"] for i in stored["mission"]["items"]] == [wp["x"]], (k, stored)
    # The next start sweeps what a kill left and keeps what was confirmed.
    (state / "params.json.tmp4242").write_text("{ torn")
    _, _, gcs = stack(state_dir=state)
    assert not list(state.glob("*.tmp*")), list(state.iterdir())
    gcs.send("param_request_read", 1, 1, b"REF_VEL_XY", -1)
    p = gcs.wait("PARAM_VALUE", lambda p: p.param_id == "REF_VEL_XY")
    assert p.param_value == f32(0.2 + 0.01 * (KILLS - 2)), p


def test_an_unwritable_state_directory_stops_the_daemon_at_start(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory\n")
    run = subprocess.run(
        [binary("autopilot"), "--config", str(write_config(tmp_path)), "--state-dir", str(blocker / "state"),
         "--plant", "tcpout:127.0.0.1:9", "--gcs", "udpin:127.0.0.1:0"],
        capture_output=True, text=True, timeout=30)
    assert run.returncode != 0, run
    assert f"state directory {blocker / 'state'} cannot be written" in run.stderr, run.stderr[-2000:]
    assert "listening on" not in run.stdout, "no link opened"


def test_a_parameter_that_would_drop_the_stored_mission_is_refused(stack, tmp_path):
    state = tmp_path / "kept"
    _, ap, gcs = stack(state_dir=state)
    wp = dict(frame=3, command=16, current=0, autocontinue=1, params=[0.0] * 4,
              x=round(ORIGIN[0] * 1e7), y=round(ORIGIN[1] * 1e7), z=-3.0)  # 3 m deep
    assert upload(gcs, [wp]).type == 0
    answer = gcs.set_param("MIS_MAX_DEPTH", 2.0)
    assert answer.param_value > 3.0, answer
    text = gcs.wait("STATUSTEXT", lambda t: "MIS_MAX_DEPTH" in t.text and "stored mission" in t.text).text
    assert "clear or change the mission first" in text, text
    ap.stop()
    # The next start still has it (a 2 m limit would have dropped it there).
    _, _, gcs = stack(state_dir=state)
    _, items = download(gcs, with_home=True)
    assert [(i["x"], i["z"]) for i in items] == [(wp["x"], wp["z"])], items
