"""Not in lockstep: plant-sim free-running (--realtime, 1 kHz measurements) and the
daemon's control thread stepping at absolute deadlines at `[control] rate_hz`. The
checks are on counts, with generous margins, never on timing precision: the machine is
shared and noisy (the timing figures are the bench's, docs/benchmarks.md)."""

import json
import math
import resource
import shutil
import time

import pytest
from conftest import Gcs, Process, binary, start_autopilot, start_plant, write_config, write_scenario
from pymavlink import mavutil

ML = mavutil.mavlink
RATE = 200.0
REALTIME = (("lockstep = true ", "lockstep = false"), ("rate_hz = 200.0", f"rate_hz = {RATE}"))


def named_values(gcs, names, timeout=10.0):
    seen = {}
    deadline = time.time() + timeout
    while time.time() < deadline and not names <= set(seen):
        m = gcs.m.recv_match(type="NAMED_VALUE_FLOAT", blocking=True, timeout=1)
        if m is not None:
            seen[m.name] = m.value
    assert names <= set(seen), f"NAMED_VALUE_FLOAT seen: {sorted(seen)}"
    return seen


def test_realtime_loop_holds_depth_at_its_rate_and_reports_its_deadlines(tmp_path):
    stats = tmp_path / "stats.json"
    plant = start_plant(write_scenario(tmp_path, "dive"), "--realtime")
    ap = start_autopilot(write_config(tmp_path, replace=REALTIME), tmp_path / "state", plant.port, "--stats", str(stats))
    started = time.time()
    try:
        gcs = Gcs(ap.gcs_port)
        gcs.arm()
        gcs.set_mode("ALT_HOLD")
        mask = 0b0000_1011_1111_1011  # only z and yaw used
        gcs.send("set_position_target_local_ned", 0, 1, 1, ML.MAV_FRAME_LOCAL_NED, mask, 0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0, 0)
        gcs.wait("LOCAL_POSITION_NED", lambda p: abs(p.z - 1.0) < 0.05, timeout=30)
        # Held for 3 s of wall time (the plant's clock is the wall's).
        until = time.time() + 3.0
        while time.time() < until:
            p = gcs.wait("LOCAL_POSITION_NED")
            assert abs(p.z - 1.0) < 0.1, p
        # The loop's deadline figures stream with the others.
        seen = named_values(gcs, {"LATE_P99", "MISSED", "JIT_P99"})
        assert seen["LATE_P99"] >= 0 and seen["MISSED"] >= 0
        gcs.wait("HEARTBEAT", lambda h: h.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED)
    finally:
        ap.stop()
        elapsed = time.time() - started
        plant.stop()
    # Either SCHED_FIFO was granted or one warning says why not and how to grant it.
    log = "\n".join(ap.stderr)
    assert "real-time control thread: SCHED_FIFO" in log or "real-time: SCHED_FIFO priority" in log, log[-2000:]
    s = json.loads(stats.read_text())
    # One step per deadline that had a new measurement: about RATE a second once the
    # plant spoke (a second or two after start), never more than the deadlines.
    served = s["lateness"]["count"]
    assert served <= RATE * elapsed * 1.05 + 10, (served, elapsed)
    assert served >= RATE * (elapsed - 6.0) * 0.5, (served, elapsed)
    assert s["steps"] + s["without_measurement"] == served, s
    assert s["steps"] >= served * 0.9, s
    assert isinstance(s["missed_deadlines"], int) and s["missed_deadlines"] >= 0
    assert s["jitter"]["count"] == s["steps"] - 1
    assert 0 <= s["lateness"]["p50_us"] <= s["lateness"]["p99_us"] <= s["lateness"]["max_us"] + 1
    assert not math.isnan(s["latency"]["p99_us"])


@pytest.mark.skipif(shutil.which("setpriv") is None, reason="needs setpriv (util-linux)")
def test_realtime_without_the_privileges_warns_once_and_flies(tmp_path):
    """Without CAP_SYS_NICE and CAP_IPC_LOCK (and this machine's RLIMIT_RTPRIO of 0,
    unless raised): one warning naming what was refused and how to grant it; the
    loop runs on."""
    plant = start_plant(write_scenario(tmp_path, "dive"), "--realtime")
    cfg = write_config(tmp_path, replace=REALTIME + (("priority = 50", "priority = 99"),))
    args = ["setpriv", "--bounding-set=-sys_nice,-ipc_lock", binary("autopilot"), "--config", str(cfg)]
    args += ["--plant", f"tcpout:127.0.0.1:{plant.port}", "--gcs", "udpin:127.0.0.1:0", "--state-dir", str(tmp_path / "state")]
    ap = Process(args, "autopilot")
    try:
        port = int(ap.wait_line(r"listening on udpin:127\.0\.0\.1:(\d+)").group(1))
        gcs = Gcs(port)
        gcs.arm()
        gcs.wait("LOCAL_POSITION_NED")
        warnings = [line for line in ap.stderr if "real-time:" in line]
        if not warnings:
            pytest.skip("SCHED_FIFO 99 granted without CAP_SYS_NICE (RLIMIT_RTPRIO raised)")
        assert len(warnings) == 1, warnings
        w = warnings[0]
        assert "WARN" in w and "SCHED_FIFO priority 99 refused" in w and "CAP_SYS_NICE" in w and "LimitRTPRIO=99" in w, w
        if resource.getrlimit(resource.RLIMIT_MEMLOCK)[0] != resource.RLIM_INFINITY:
            assert "memory not locked" in w and "LimitMEMLOCK=infinity" in w, w
    finally:
        ap.stop()
        plant.stop()
