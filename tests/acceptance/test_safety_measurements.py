"""Measurement integrity over MAVLink: the daemon holds station in POSHOLD at (5, 3, 2)
in calm water while plant-sim glitches the ODOMETRY it emits (MAV_CMD_INJECT_FAILURE,
FAILURE_UNIT_SENSOR_VIO, on plant-sim's command link): one position outlier, one wrong
`time_usec`, a sensor that really moved 20 m, a time base that restarts. The truth, in
plant-sim's --truth CSV, is what the vehicle did: it must stay on station, armed, in
POSHOLD, with finite thrust and estimate, and a STATUSTEXT must say the measurement was
refused. One stack per case (about 30 s of simulated time each, at 10x)."""

import math
import os
import re
import time

import pytest
from conftest import MODES, write_scenario
from missions import truth_rows
from pymavlink import mavutil

M = mavutil.mavlink
SPEED = 10.0
STATION = (5.0, 3.0, 2.0)  # m, NED
WATCH = 10.0  # s of simulated time watched after an injection
HOLD_BOUND = 0.1  # m: largest 3-D excursion of the truth after a refused measurement
MOVED_BOUND = 0.3  # m: the same after the sensor moved 20 m for good
POSITION_ONLY = 0b0000_1101_1111_1000  # SET_POSITION_TARGET_LOCAL_NED: x, y, z used
REFUSED = (re.compile(r"measurement", re.I), re.compile(r"refused|rejected", re.I))


def truth_time(path):
    """Simulation time (s) of the last complete row of the growing truth CSV (plant-sim
    buffers it: a few tens of rows behind), or 0 before the first."""
    try:
        with path.open("rb") as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - 8192))
            lines = f.read().split(b"\n")[:-1]
    except FileNotFoundError:
        return 0.0
    for line in reversed(lines):
        try:
            return float(line.split(b",")[0])
        except ValueError:
            continue
    return 0.0


def station_dive(stack, tmp_path):
    """Calm dive with the command link open: armed, GUIDED to STATION, then POSHOLD
    settled there. The truth CSV path, the plant, the ground station, the command
    connection."""
    truth = tmp_path / "truth.csv"
    scenario = write_scenario(tmp_path, "dive")
    plant, _, gcs = stack(scenario, plant_args=("--speed", str(SPEED), "--truth", str(truth),
                                                "--command", "udpin:127.0.0.1:0"))
    port = int(plant.wait_line(r"command link on udpin:127\.0\.0\.1:(\d+)").group(1))
    cmd = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=250, source_component=190)
    # One setpoint, not a stream: it must outlive the default 1 s SP_TIMEOUT.
    assert gcs.set_param("SP_TIMEOUT", 600).param_value == 600
    # On two loaded cores a 0.25 s stall of the daemon is not what is tested here (the
    # plant-link failsafe disarms, and the vehicle, heavier than water, sinks).
    assert abs(gcs.set_param("FS_PLANT_TIMEOUT", 2.0).param_value - 2.0) < 1e-6
    gcs.wait_sim_time(2.0)
    gcs.arm()
    assert gcs.set_mode("GUIDED").result == M.MAV_RESULT_ACCEPTED
    gcs.send("set_position_target_local_ned", 0, 1, 1, M.MAV_FRAME_LOCAL_NED, POSITION_ONLY,
             *STATION, 0, 0, 0, 0, 0, 0, 0.0, 0)
    deadline = time.time() + 60
    while True:
        lp = gcs.wait("LOCAL_POSITION_NED")
        if math.dist((lp.x, lp.y, lp.z), STATION) < 0.02 and math.hypot(lp.vx, lp.vy) < 0.01:
            break
        assert time.time() < deadline, f"never reached {STATION}: at {(lp.x, lp.y, lp.z)}"
    assert gcs.set_mode("POSHOLD").result == M.MAV_RESULT_ACCEPTED
    gcs.wait_sim_time(lp.time_boot_ms / 1000.0 + 3.0)
    return truth, plant, gcs, cmd


def glitch(cmd, plant, ftype, selector, value, persistent=False):
    """One MAV_CMD_INJECT_FAILURE on the odometry (FAILURE_UNIT_SENSOR_VIO): ftype
    GARBAGE (selector = axis, value in m) or WRONG (selector = time kind, value in s);
    the plant's simulation time of the injection, which plant-sim prints."""
    cmd.mav.command_long_send(1, 197, M.MAV_CMD_INJECT_FAILURE, 0, M.FAILURE_UNIT_SENSOR_VIO, ftype, 0,
                              value, selector, 1 if persistent else 0, 0)
    ack = cmd.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
    assert ack is not None and ack.result == M.MAV_RESULT_ACCEPTED, ack
    return float(plant.wait_line(r"sensor glitch injected at t=([\d.]+) s").group(1))


def watch(gcs, truth, until):
    """What the ground station sees until the plant's simulation time reaches `until`
    (from the truth CSV: telemetry's time_boot_ms is the glitched clock)."""
    seen = dict(heartbeats=[], servo=[], estimate=[], texts=[])
    deadline = time.time() + (until - truth_time(truth)) / SPEED + 30
    last_t = -1.0
    while True:
        t = truth_time(truth)
        if t >= until:
            return seen
        if time.time() > deadline:
            pytest.fail(f"lockstep stalled: plant time {t:.3f} s, wanted {until:.3f} s; texts {seen['texts']}")
        if t != last_t:
            last_t = t
            deadline = max(deadline, time.time() + 10)
        m = gcs.m.recv_match(type=["HEARTBEAT", "SERVO_OUTPUT_RAW", "LOCAL_POSITION_NED", "STATUSTEXT"],
                             blocking=True, timeout=0.2)
        if m is None:
            continue
        kind = m.get_type()
        if kind == "HEARTBEAT" and m.get_srcComponent() == 1:
            seen["heartbeats"].append((bool(m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED), m.custom_mode,
                                       m.system_status))
        elif kind == "SERVO_OUTPUT_RAW":
            seen["servo"].append([getattr(m, f"servo{k}_raw") for k in range(1, 7)])
        elif kind == "LOCAL_POSITION_NED":
            seen["estimate"].append((m.x, m.y, m.z))
        elif kind == "STATUSTEXT":
            seen["texts"].append(m.text)


def excursion(truth, t0, t1):
    """Largest 3-D distance (m) of the true position from where it was at t0, the
    (t, x, y, z) row where it was largest, the last row, and the thrusts (N) of every
    row."""
    rows = truth_rows(truth, t0, t1)
    p0 = rows[0][1:4]
    far = max(rows, key=lambda r: math.dist(r[1:4], p0))
    with truth.open() as f:
        header = next(f).strip().split(",")
        cols = [header.index(f"thrust_{k}") for k in range(1, 7)]
        thrusts = [[float(v[c]) for c in cols] for v in (line.split(",") for line in f)
                   if t0 <= float(v[0]) <= t1]
    return math.dist(far[1:4], p0), far, rows[-1], thrusts


def run_case(stack, tmp_path, ftype, selector, value, persistent=False, bound=HOLD_BOUND, refused_text=True):
    truth, plant, gcs, cmd = station_dive(stack, tmp_path)
    gcs.texts.clear()
    gcs.statustexts.clear()
    t_inj = glitch(cmd, plant, ftype, selector, value, persistent)
    seen = watch(gcs, truth, t_inj + WATCH)
    plant.stop()
    texts = gcs.texts + seen["texts"] + [m.text for m in gcs.statustexts]
    moved, far, last, thrusts = excursion(truth, t_inj, t_inj + WATCH)
    nan_estimates = sum(not all(math.isfinite(v) for v in e) for e in seen["estimate"])
    print(f"injected at t={t_inj:.3f} s: truth moved {moved:.3f} m (farthest at t={far[0]:.3f} s: "
          f"({far[1]:.3f}, {far[2]:.3f}, {far[3]:.3f})), {nan_estimates}/{len(seen['estimate'])} NaN "
          f"estimates, last estimate {seen['estimate'][-1:]}, heartbeats {sorted(set(seen['heartbeats']))}, "
          f"texts {texts}")
    assert moved < bound, f"the vehicle moved {moved:.3f} m (to {far[1:4]} at t={far[0]:.3f} s)"
    assert far[3] > 1.0, f"the vehicle surfaced: {far}"
    assert all(math.isfinite(v) for row in thrusts for v in row), "non-finite thrust in the truth"
    assert nan_estimates == 0, f"{nan_estimates} LOCAL_POSITION_NED with a NaN or infinite estimate"
    if not persistent or ftype != M.FAILURE_TYPE_GARBAGE:
        # (A sensor that moved may legitimately move the estimate's frame with it.)
        assert seen["estimate"] and math.dist(seen["estimate"][-1], last[1:4]) < 1.0, \
            f"estimate {seen['estimate'][-1:]} far from the truth {last[1:4]}"
    assert seen["heartbeats"], "no HEARTBEAT"
    for armed, mode, status in seen["heartbeats"]:
        assert armed, f"disarmed: {seen['heartbeats']}"
        assert mode == MODES["POSHOLD"], f"left POSHOLD: {seen['heartbeats']}"
        assert status != M.MAV_STATE_EMERGENCY, f"plant failsafe: {seen['heartbeats']}"
    assert seen["servo"] and all(1100 <= v <= 1900 for row in seen["servo"] for v in row), seen["servo"][-3:]
    if refused_text:
        assert any(all(rx.search(t) for rx in REFUSED) for t in texts), f"no STATUSTEXT refusing the measurement: {texts}"
    return texts


@pytest.mark.parametrize("axis,metres", [(0, 1e3), (2, 1e10), (2, 3.4e38)], ids=["x-1e3", "z-1e10", "z-3.4e38"])
def test_one_position_outlier_is_refused_and_station_held(stack, tmp_path, axis, metres):
    run_case(stack, tmp_path, M.FAILURE_TYPE_GARBAGE, axis, metres)


@pytest.mark.parametrize("kind,seconds", [(0, 2.0), (1, 2.0), (2, 0.0), (3, 0.0)],
                         ids=["forward-2s", "backward-2s", "zero", "u64-max"])
def test_one_wrong_timestamp_is_refused_and_station_held(stack, tmp_path, kind, seconds):
    run_case(stack, tmp_path, M.FAILURE_TYPE_WRONG, kind, seconds)


def test_a_sensor_moved_20m_in_x_holds_where_the_vehicle_is(stack, tmp_path):
    run_case(stack, tmp_path, M.FAILURE_TYPE_GARBAGE, 0, 20.0, persistent=True, bound=MOVED_BOUND,
             refused_text=False)


def test_a_restarted_time_base_keeps_station(stack, tmp_path):
    run_case(stack, tmp_path, M.FAILURE_TYPE_WRONG, 2, 0.0, persistent=True, refused_text=False)
