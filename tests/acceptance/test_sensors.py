"""The daemon flying on the realistic sensor suite alone (issue 12): plant-sim with
`ideal_pose = false` sends no ODOMETRY, only HIL_SENSOR (the 250 Hz lockstep tick:
IMU, magnetometer, pressure), VISION_SPEED_ESTIMATE (the DVL, 5 Hz) and GPS_INPUT
(acoustic fixes, 1 Hz, 0.5 s late); the daemon's navigator fuses them and the control
loop flies on its estimate. Figures come from plant-sim's ground truth (`--truth`).

* station keeping 2 m deep in realistic_current.toml's 0.3 m/s current for 120 s;
* the shipped survey in AUTO in calm water (realistic.toml);
* ESTIMATOR_STATUS and SYS_STATUS's sensor bits, present and healthy;
* a thruster switched off at run time (MAV_CMD_INJECT_FAILURE) named within a second,
  the fault detector's residual then being the IMU's; no declaration in any other
  test of the suite.

The issue's targets: horizontal RMS <= 0.15 m and max <= 0.5 m, depth RMS <= 0.02 m,
heading RMS <= 1 deg while holding station; cross-track <= 0.3 m along the survey.
A target the daemon does not meet today is asserted as measured, with a margin, and
said (`GAPS`): the test then guards against regressions, not for the target."""

import json
import math
import re
import time

from conftest import CONFIG, Gcs, start_autopilot, start_plant, wrap, write_config, write_scenario
from missions import cross_track, local_points, read_waypoints, truth_rows, upload
from pymavlink import mavutil
from test_faults import station_excursion, switch_off

M = mavutil.mavlink
# Lockstep paced at this many times real time: pymavlink and the daemon keep up at
# 250 Hz on a loaded 2-core machine (pacing is exact: plant-sim.md).
SPEED = 10.0
HOLD = 120.0  # s of station keeping measured
DEPTH = 2.0
SURVEY = CONFIG / "missions" / "survey6.waypoints"

# Issue 12's targets, and what the daemon is held to where it does not meet one (the
# measured figure and a margin; see docs/sensors.md, "In the daemon").
TARGETS = {"h_rms": 0.15, "h_max": 0.5, "z_rms": 0.02, "psi_rms_deg": 1.0, "cross_track": 0.3}
GAPS = {}
FAULT_DRIFT = 1.0  # m in the 10 s after a horizontal thruster is switched off


def bound(name):
    return GAPS.get(name, TARGETS[name])


def blind(tmp_path, name, base):
    """A copy of a realistic scenario without the ideal pose."""
    return write_scenario(tmp_path, name, base=base, replace=[("ideal_pose = true", "ideal_pose = false")])


def declarations(gcs):
    """The fault detector's STATUSTEXTs so far. It runs on the sensor suite as on the
    ideal pose (its residual is then the IMU's: docs/fault-detection.md), so a test
    with no thruster fault asserts there are none."""
    return [t for t in gcs.texts if t.startswith("Thruster")]


def arm_when_ready(gcs, timeout=30.0):
    """Arms once the navigator is healthy and the loop's estimate has converged (the
    pre-arm check refuses before; MANUAL, no thrust, meanwhile)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        ack = gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        if ack.result == M.MAV_RESULT_ACCEPTED:
            return gcs.sim_time()
        time.sleep(0.2)
    raise AssertionError(f"arming refused: {gcs.texts[-8:]}")


def dive(gcs, depth):
    """ALT_HOLD to `depth` at heading 0, then POSHOLD; returns the simulation time."""
    assert gcs.set_mode("ALT_HOLD").result == M.MAV_RESULT_ACCEPTED
    gcs.send("set_position_target_local_ned", 0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0b0000101111111011,
             0, 0, depth, 0, 0, 0, 0, 0, 0, 0.0, 0)
    reached = gcs.wait("LOCAL_POSITION_NED", lambda p: abs(p.z - depth) < 0.02, timeout=60)
    gcs.wait_sim_time(reached.time_boot_ms / 1000.0 + 3.0)
    assert gcs.set_mode("POSHOLD").result == M.MAV_RESULT_ACCEPTED
    return gcs.sim_time()


def stats_of(ap, path):
    """The daemon's `--stats` (written at exit): its sensing counters."""
    ap.stop()
    return json.loads(path.read_text())["sensing"]


def psi_rows(path, t0, t1):
    """(t, psi) of a truth CSV within [t0, t1]."""
    rows = []
    with path.open() as f:
        next(f)
        for line in f:
            v = line.split(",")
            t = float(v[0])
            if t0 <= t <= t1:
                rows.append((t, float(v[4])))
    return rows


def rms(values):
    return math.sqrt(sum(v * v for v in values) / len(values))


def test_station_keeping_in_a_current_on_the_sensors_alone(stack, tmp_path):
    truth, stats = tmp_path / "truth.csv", tmp_path / "stats.json"
    scenario = blind(tmp_path, "blind_current", "realistic_current.toml")
    plant, ap, gcs = stack(scenario, plant_args=("--speed", str(SPEED), "--truth", str(truth)),
                           autopilot_args=("--stats", str(stats)))
    wall0 = time.time()
    t_armed = arm_when_ready(gcs)
    t_hold = dive(gcs, DEPTH)
    # The station: POSHOLD's reference, once at rest (entered at the estimate with its
    # velocity, drifting in the current, the reference comes to rest within seconds).
    gcs.wait_sim_time(t_hold + 5.0)
    target = gcs.wait("POSITION_TARGET_LOCAL_NED", timeout=10)
    t0 = target.time_boot_ms / 1000.0
    gcs.wait_sim_time(t0 + HOLD, timeout=HOLD / SPEED + 60)
    last = gcs.wait("POSITION_TARGET_LOCAL_NED", timeout=10)
    moved = math.hypot(last.x - target.x, last.y - target.y)
    assert moved < 0.05, f"the station moved {moved:.3f} m: {gcs.texts}"
    texts = list(gcs.texts)
    plant.stop()
    counts = stats_of(ap, stats)
    rows = truth_rows(truth, t0, t0 + HOLD)
    assert rows and rows[-1][0] >= t0 + HOLD - 1.0, "truth CSV does not cover the hold"
    h = [math.hypot(r[1] - target.x, r[2] - target.y) for r in rows]
    z = [r[3] - target.z for r in rows]
    psi = [wrap(p - target.yaw) for _, p in psi_rows(truth, t0, t0 + HOLD)]
    got = {"h_rms": rms(h), "h_max": max(h), "z_rms": rms(z), "psi_rms_deg": math.degrees(rms(psi))}
    print(f"armed at {t_armed:.1f} s, POSHOLD at {t_hold:.1f} s, {HOLD:.0f} s from {t0:.1f} s at --speed {SPEED:g} "
          f"({time.time() - wall0:.0f} s of wall time); station {target.x:.3f}, {target.y:.3f}, {target.z:.3f} m, "
          f"{math.degrees(target.yaw):.2f} deg")
    assert abs(target.z - DEPTH) < 0.03, target
    print("station keeping, truth: horizontal RMS {h_rms:.3f} m, max {h_max:.3f} m, depth RMS {z_rms:.4f} m, "
          "heading RMS {psi_rms_deg:.2f} deg".format(**got))
    print(f"sensing counters: {json.dumps(counts)}")
    declared = [t for t in texts if t.startswith("Thruster")]  # as declarations(gcs)
    print(f"fault declarations: {len(declared)} {declared[:3]}")
    assert not declared, texts
    assert counts["flying"] == "fused" and counts["odometry_not_flown"] == 0, counts
    for k, v in got.items():
        if k in GAPS:
            print(f"{k}: target {TARGETS[k]}, measured {v:.3f}: held to {GAPS[k]} (a gap)")
        assert v <= bound(k), (k, v, bound(k))


def test_a_thruster_switched_off_is_named_on_the_sensors_alone(stack, tmp_path):
    """realistic_current.toml without the ideal pose, plant-sim's command link open:
    POSHOLD 2 m deep, then thruster 3 switched off. The detector must name it within
    1 s of simulated time and name no other. With surge and yaw held, the three
    horizontal thrusters left give at most 57 N of sway (thruster 2 in reverse against
    4): less than the 80 N the 0.3 m/s cross current's drag needs, so the vehicle
    drifts downstream, about 0.045 m/s (measured); bounded here at FAULT_DRIFT."""
    truth = tmp_path / "truth.csv"
    scenario = blind(tmp_path, "blind_fault", "realistic_current.toml")
    plant, _, gcs = stack(scenario, plant_args=("--speed", str(SPEED), "--truth", str(truth),
                                                "--command", "udpin:127.0.0.1:0"))
    port = int(plant.wait_line(r"command link on udpin:127\.0\.0\.1:(\d+)").group(1))
    cmd = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=250, source_component=190)
    arm_when_ready(gcs)
    t_hold = dive(gcs, DEPTH)
    gcs.wait_sim_time(t_hold + 10.0)
    assert not declarations(gcs), gcs.texts
    injected = switch_off(cmd, plant, 3)
    gcs.wait_sim_time(injected + 10.0, timeout=10.0 / SPEED + 60)
    texts = declarations(gcs)
    plant.stop()
    print(f"thruster 3 off at {injected:.3f} s: {texts}")
    assert texts and texts[0].startswith("Thruster 3 dead"), gcs.texts
    declared = float(re.search(r"t=([\d.]+)s", texts[0]).group(1))
    print(f"{texts[0]!r}: {declared - injected:.2f} s after the injection")
    assert 0.0 <= declared - injected <= 1.0, (texts[0], injected)
    assert all(t.startswith("Thruster 3") for t in texts), texts
    excursion = station_excursion(truth, injected - 0.5, injected + 10.0)
    print(f"largest horizontal excursion from station after the fault: {excursion:.3f} m")
    assert excursion <= FAULT_DRIFT, excursion


def test_survey_in_auto_on_the_sensors_alone(stack, tmp_path):
    truth = tmp_path / "truth.csv"
    scenario = blind(tmp_path, "blind_calm", "realistic.toml")
    plant, _, gcs = stack(scenario, plant_args=("--speed", str(SPEED), "--truth", str(truth)))
    home, items = read_waypoints(SURVEY, with_home=True)
    assert upload(gcs, items, home=home).type == M.MAV_MISSION_ACCEPTED
    arm_when_ready(gcs)
    assert gcs.set_mode("POSHOLD").result == M.MAV_RESULT_ACCEPTED
    t_auto = gcs.sim_time()
    assert gcs.set_mode("AUTO").result == M.MAV_RESULT_ACCEPTED
    reached = []
    deadline = time.time() + 400 / SPEED + 30
    while time.time() < deadline:
        m = gcs.wait(["MISSION_ITEM_REACHED", "HEARTBEAT"], timeout=10)
        if m.get_type() == "MISSION_ITEM_REACHED":
            reached.append(m.seq)
        elif m.custom_mode == 16 and reached:  # POSHOLD at the end
            break
    t_done = gcs.sim_time()
    gcs.wait("STATUSTEXT", lambda s: "Mission complete" in s.text)
    assert not declarations(gcs), gcs.texts
    plant.stop()
    assert reached == [1, 2, 3, 4, 5, 6], reached
    rows = truth_rows(truth, t_auto, t_done)
    path = [rows[0][1:]] + local_points(items)
    worst, t_worst = max((cross_track(path, r[1:]), r[0]) for r in rows)
    final = math.dist(rows[-1][1:], path[-1])
    print(f"AUTO at {t_auto:.1f} s, done at {t_done:.1f} s: largest cross-track from truth {worst:.3f} m "
          f"at {t_worst:.1f} s; final error {final:.3f} m")
    assert worst <= bound("cross_track"), worst
    assert final < 0.3, final


def test_estimator_status_and_sensor_health_bits(stack, tmp_path):
    stats = tmp_path / "stats.json"
    scenario = blind(tmp_path, "blind_status", "realistic.toml")
    plant, ap, gcs = stack(scenario, plant_args=("--speed", str(SPEED)), autopilot_args=("--stats", str(stats)))
    arm_when_ready(gcs)
    assert gcs.interval(M.MAVLINK_MSG_ID_ESTIMATOR_STATUS, 5.0).result == M.MAV_RESULT_ACCEPTED
    t0 = gcs.sim_time()
    suite = {
        "3D gyro": M.MAV_SYS_STATUS_SENSOR_3D_GYRO,
        "3D accel": M.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
        "3D mag": M.MAV_SYS_STATUS_SENSOR_3D_MAG,
        "absolute pressure": M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE,
        "GPS (acoustic fixes)": M.MAV_SYS_STATUS_SENSOR_GPS,
        "AHRS": M.MAV_SYS_STATUS_AHRS,
    }
    est, sys = [], []
    deadline = time.time() + 60
    while time.time() < deadline and (len(sys) < 5 or len(est) < 20):
        m = gcs.wait(["ESTIMATOR_STATUS", "SYS_STATUS"], timeout=10)
        (est if m.get_type() == "ESTIMATOR_STATUS" else sys).append(m)
    t1 = gcs.sim_time()
    plant.stop()
    counts = stats_of(ap, stats)
    rate = len(est) / max(t1 - t0, 1e-3) * SPEED
    print(f"{len(est)} ESTIMATOR_STATUS over {t1 - t0:.1f} s of simulation (about {rate:.1f} per wall second)")
    flags = M.ESTIMATOR_ATTITUDE | M.ESTIMATOR_VELOCITY_HORIZ | M.ESTIMATOR_VELOCITY_VERT \
        | M.ESTIMATOR_POS_HORIZ_REL | M.ESTIMATOR_POS_HORIZ_ABS | M.ESTIMATOR_POS_VERT_ABS
    good = [e for e in est if e.flags & flags == flags]
    print(f"last: flags {est[-1].flags:#x}, vel_ratio {est[-1].vel_ratio:.2f}, pos_horiz_ratio "
          f"{est[-1].pos_horiz_ratio:.2f}, pos_vert_ratio {est[-1].pos_vert_ratio:.2f}, mag_ratio "
          f"{est[-1].mag_ratio:.2f}, accuracy {est[-1].pos_horiz_accuracy:.3f} m / {est[-1].pos_vert_accuracy:.4f} m")
    assert len(good) >= 0.9 * len(est), [hex(e.flags) for e in est]
    for e in good:
        assert 0.0 < e.pos_horiz_accuracy < 0.3 and 0.0 < e.pos_vert_accuracy < 0.02, e
        assert e.vel_ratio < 1.0 and e.pos_vert_ratio < 1.0 and e.mag_ratio < 1.0, e
    for name, bit in suite.items():
        assert all(s.onboard_control_sensors_present & bit for s in sys), name
        assert all(s.onboard_control_sensors_enabled & bit for s in sys), name
        healthy = sum(bool(s.onboard_control_sensors_health & bit) for s in sys)
        assert healthy >= len(sys) - 1, (name, healthy, len(sys))
    # No ideal position sensor: the loop flies on the fused estimate.
    assert not any(s.onboard_control_sensors_present & M.MAV_SYS_STATUS_SENSOR_VISION_POSITION for s in sys)
    print(f"sensing counters: {json.dumps(counts)}")
    assert counts["flying"] == "fused" and counts["ticks_flown"] > 0, counts


def test_not_in_lockstep_the_control_thread_flies_the_fused_estimate(tmp_path):
    """plant-sim free-running (--realtime): the HIL_SENSOR ticks that came since the
    previous deadline go to the observer, the newest steps the law (run/clocked.rs)."""
    stats = tmp_path / "stats.json"
    plant = start_plant(blind(tmp_path, "blind_rt", "realistic.toml"), "--realtime")
    config = write_config(tmp_path, replace=(("lockstep = true ", "lockstep = false"),))
    ap = start_autopilot(config, tmp_path / "state", plant.port, "--stats", str(stats))
    try:
        gcs = Gcs(ap.gcs_port)
        arm_when_ready(gcs)
        assert gcs.set_mode("ALT_HOLD").result == M.MAV_RESULT_ACCEPTED
        gcs.send("set_position_target_local_ned", 0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0b0000101111111011,
                 0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0.0, 0)
        gcs.wait("LOCAL_POSITION_NED", lambda p: abs(p.z - 1.0) < 0.05, timeout=30)
        until = time.time() + 2.0
        while time.time() < until:
            p = gcs.wait("LOCAL_POSITION_NED")
            assert abs(p.z - 1.0) < 0.1, p
    finally:
        ap.stop()
        plant.stop()
    counts = json.loads(stats.read_text())["sensing"]
    print(f"not in lockstep: {counts['ticks_flown']} ticks flown, {counts['ticks_held']} held")
    assert counts["flying"] == "fused" and counts["ticks_flown"] > 1000, counts
