"""The failsafes of the fused estimate (issue 12), over real sockets: plant-sim without
the ideal pose scripts the sensor failures, the daemon flies on its navigator, and
every figure comes from plant-sim's truth CSV (docs/sensors.md, "Failsafes").

* a 30 s fix dropout mid-survey (realistic_dropout.toml): dead reckoning on the DVL is
  said, the mission goes on (FS_EKF_THRESH 1 m is far above the 1-sigma reached), the
  drift is said when the fixes return, the survey completes on track;
* the same with the DVL lost too: on the accelerometer alone the 1-sigma crosses
  FS_EKF_THRESH some 14 s later, and FS_EKF_ACTION (3, ALT_HOLD) holds depth and
  heading; AUTO resumes once it is back;
* 5 m fix spikes are refused by the gate (counted in `--stats`), never flown;
* a pressure sensor reading NaN (realistic_pressure_failure.toml): the depth is lost
  and FS_DEPTH_ACTION (3) surfaces, thrusting up without depth control."""

import json
import math
import re
import time

from conftest import CONFIG, write_config, write_scenario
from missions import cross_track, local_points, read_waypoints, truth_rows, upload
from pymavlink import mavutil
from test_sensors import SPEED, arm_when_ready, blind, declarations, dive, stats_of

M = mavutil.mavlink
SURVEY = CONFIG / "missions" / "survey6.waypoints"
# Largest cross-track from truth along the survey with 30 s of dead reckoning (m): the
# issue's 0.3 m target holds (measured 0.15-0.2 m; test_sensors.py's survey without
# the dropout: 0.14-0.16 m).
CROSS_TRACK = 0.3


def patient(tmp_path):
    """The shipped configuration with FS_PLANT_TIMEOUT 2 s of wall time: on a loaded
    2-core machine plant-sim at 10x can stall past the default 0.25 s, and a lost plant
    link disarms (what these tests look at is the navigation's failsafes)."""
    return write_config(tmp_path, replace=[("plant_timeout = 0.25", "plant_timeout = 2.0")])


def estimator_often(gcs):
    """ESTIMATOR_STATUS at 20 Hz of wall time (2 Hz of simulation time at --speed 10;
    the default 1 Hz is one every 10 s of it)."""
    assert gcs.interval(M.MAVLINK_MSG_ID_ESTIMATOR_STATUS, 20).result == M.MAV_RESULT_ACCEPTED


def texts_with(gcs, pattern):
    return [t for t in gcs.texts if re.search(pattern, t)]


def fly_survey(stack, tmp_path, replace=()):
    """survey6 in AUTO on realistic_dropout.toml (plus `replace`); returns the
    processes, the ground station, the mission's items and home, and AUTO's start."""
    truth, stats = tmp_path / "truth.csv", tmp_path / "stats.json"
    scenario = write_scenario(tmp_path, "dropout", base="realistic_dropout.toml", replace=replace)
    plant, ap, gcs = stack(scenario, plant_args=("--speed", str(SPEED), "--truth", str(truth)),
                           autopilot_args=("--stats", str(stats)), config=patient(tmp_path))
    home, items = read_waypoints(SURVEY, with_home=True)
    assert upload(gcs, items, home=home).type == M.MAV_MISSION_ACCEPTED
    estimator_often(gcs)
    arm_when_ready(gcs)
    assert gcs.set_mode("POSHOLD").result == M.MAV_RESULT_ACCEPTED
    t_auto = gcs.sim_time()
    assert t_auto < 18.0, f"AUTO must start before the dropout at 20 s: {t_auto}"
    assert gcs.set_mode("AUTO").result == M.MAV_RESULT_ACCEPTED
    return plant, ap, gcs, items, t_auto, truth, stats


def until_done(gcs, reached, timeout):
    """Follows the mission to its end (POSHOLD after the last item)."""
    sigma = []
    deadline = time.time() + timeout
    while time.time() < deadline:
        m = gcs.wait(["MISSION_ITEM_REACHED", "HEARTBEAT", "ESTIMATOR_STATUS"], timeout=10)
        if m.get_type() == "MISSION_ITEM_REACHED":
            reached.append(m.seq)
        elif m.get_type() == "ESTIMATOR_STATUS":
            sigma.append((m.time_usec * 1e-6, m.pos_horiz_accuracy))
        elif m.custom_mode == 16 and reached and reached[-1] == 6:
            return sigma
    raise AssertionError(f"mission not done: {reached} {gcs.texts}")


def test_a_thirty_second_fix_dropout_mid_survey_is_dead_reckoned_and_the_survey_completes(stack, tmp_path):
    plant, ap, gcs, items, t_auto, truth, stats = fly_survey(stack, tmp_path)
    reached = []
    sigma = until_done(gcs, reached, 400 / SPEED + 30)
    t_done = gcs.sim_time()
    gcs.wait("STATUSTEXT", lambda s: "Mission complete" in s.text)
    plant.stop()
    assert not declarations(gcs), gcs.texts  # the detector on, no thruster fault
    counts = stats_of(ap, stats)
    texts = gcs.texts
    # The scripted 30 s, and maybe a few seconds now and then: with 5 % of the fixes
    # lost and 2 % refused, two missed in a row are 3.5 s without one.
    no_fix = texts_with(gcs, r"^Navigation: no position fix for \d+ s, dead reckoning$")
    back = texts_with(gcs, r"^Navigation: position fixes back after (29|3[0-3]) s, drift [\d.]+ m")
    assert no_fix and len(back) == 1, texts
    assert not texts_with(gcs, "failsafe|position lost"), texts
    assert reached == [1, 2, 3, 4, 5, 6], reached
    gap = float(re.search(r"after (\d+) s", back[0]).group(1))
    drift = float(re.search(r"drift ([\d.]+) m", back[0]).group(1))
    before = [s for t, s in sigma if 15.0 <= t < 20.0]
    during = [s for t, s in sigma if 20.0 <= t < 50.5]
    rows = truth_rows(truth, t_auto, t_done)
    path = [rows[0][1:]] + local_points(items)
    worst, t_worst = max((cross_track(path, r[1:]), r[0]) for r in rows)
    in_dropout = max(cross_track(path, r[1:]) for r in rows if 20.0 <= r[0] <= 52.0)
    print(f"AUTO {t_auto:.1f}-{t_done:.1f} s; {no_fix[0]} / {back[0]}; ESTIMATOR_STATUS horizontal accuracy "
          f"{max(before):.3f} m before, {max(during):.3f} m at most in the dropout; cross-track from truth: "
          f"{worst:.3f} m at {t_worst:.1f} s ({in_dropout:.3f} m in the dropout); failsafes {counts['failsafes']}")
    assert 29.0 <= gap <= 33.0, gap
    assert drift < 0.5, drift
    assert max(during) < 0.5 and max(during) > max(before), (before, during)
    assert counts["failsafes"]["dead_reckoning"] == len(no_fix), counts
    assert counts["failsafes"]["position_lost"] == 0, counts
    assert worst <= CROSS_TRACK, worst


def test_losing_the_dvl_too_loses_the_position_holds_depth_and_heading_then_auto_resumes(stack, tmp_path):
    lock = ("# lock_losses = [[25.0, 40.0]]", "lock_losses = [[25.0, 50.0]]")
    plant, ap, gcs, items, t_auto, truth, stats = fly_survey(stack, tmp_path, replace=[lock])
    acted = gcs.wait("STATUSTEXT", lambda s: "Navigation failsafe: AUTO needs a position: ALT_HOLD" in s.text,
                     timeout=40 / SPEED + 20)
    t_acted = gcs.sim_time()
    gcs.wait("HEARTBEAT", lambda h: h.custom_mode == 2)
    lost = texts_with(gcs, r"position lost, 1-sigma")
    assert texts_with(gcs, "DVL velocity lost") and lost, gcs.texts
    # Entering AUTO while the position is lost: refused, with the reason.
    assert gcs.set_mode("AUTO").result == M.MAV_RESULT_DENIED
    try:
        gcs.wait("STATUSTEXT", lambda s: "AUTO requires a position" in s.text, timeout=5)
    except AssertionError:
        pass
    assert texts_with(gcs, "AUTO requires a position: the navigator's position is lost"), gcs.texts
    # Depth held meanwhile; the fixes come back at 50 s, then the position is good.
    gcs.wait("STATUSTEXT", lambda s: "position good again" in s.text, timeout=40 / SPEED + 20)
    t_good = gcs.sim_time()
    del gcs.statustexts[:]
    # The first fix moves the fused position by the drift: the loop's measurement gate
    # refuses the jump, then takes it and holds where the vehicle is (safety.md). AUTO
    # once that is done.
    try:
        gcs.wait("STATUSTEXT", lambda s: s.text.startswith("Position jumped"), timeout=5)
    except AssertionError:
        pass
    assert gcs.set_mode("AUTO").result == M.MAV_RESULT_ACCEPTED
    reached = []
    until_done(gcs, reached, 400 / SPEED + 30)
    plant.stop()
    assert not declarations(gcs), gcs.texts  # the detector on, no thruster fault
    counts = stats_of(ap, stats)
    rows = truth_rows(truth, t_acted, t_good)
    depth_err = max(abs(r[3] - rows[0][3]) for r in rows)
    print(f"{lost[0]} / {acted.text} at {t_acted:.1f} s; good again at {t_good:.1f} s: "
          f"{texts_with(gcs, 'good again|fixes back')}; depth from {rows[0][3]:.2f} m while held: {depth_err:.3f} m; "
          f"reached {reached}; failsafes {counts['failsafes']}")
    assert 30.0 < t_acted < 48.0, t_acted
    assert depth_err < 0.1, depth_err
    assert reached and reached[-1] == 6, reached
    assert counts["failsafes"]["position_lost"] == 1 and counts["failsafes"]["dvl_lost"] >= 1, counts


def test_five_metre_fix_spikes_are_refused_and_never_flown(stack, tmp_path):
    truth, stats = tmp_path / "truth.csv", tmp_path / "stats.json"
    # 5 % of the fixes are 5 m spikes (realistic.toml: 2 %).
    scenario = blind(tmp_path, "spiky", "realistic.toml")
    text = scenario.read_text().replace("outlier_probability = 0.02", "outlier_probability = 0.05")
    scenario.write_text(text)
    plant, ap, gcs = stack(scenario, plant_args=("--speed", str(SPEED), "--truth", str(truth)),
                           autopilot_args=("--stats", str(stats)), config=patient(tmp_path))
    estimator_often(gcs)
    arm_when_ready(gcs)
    t_hold = dive(gcs, 2.0)
    gcs.wait_sim_time(t_hold + 5.0)
    target = gcs.wait("POSITION_TARGET_LOCAL_NED", timeout=10)
    t0 = target.time_boot_ms / 1000.0
    glitches = 0
    deadline = time.time() + 100 / SPEED + 30
    while time.time() < deadline:
        e = gcs.wait("ESTIMATOR_STATUS", timeout=10)
        if e.time_usec * 1e-6 >= t0 + 100:
            break
        glitches += bool(e.flags & M.ESTIMATOR_GPS_GLITCH)
    plant.stop()
    assert not declarations(gcs), gcs.texts  # the detector on, no thruster fault
    counts = stats_of(ap, stats)
    fix = dict(counts["kinds"])["fix"]
    refused = dict(fix["refused"]).get("innovation", 0)
    rows = truth_rows(truth, t0, t0 + 100)
    h = [math.hypot(r[1] - target.x, r[2] - target.y) for r in rows]
    print(f"fix counters {json.dumps(fix)}; ESTIMATOR_STATUS with GPS_GLITCH: {glitches}; truth from the "
          f"station over 100 s: max {max(h):.3f} m")
    assert refused >= 3 and fix["reacquired"] == 0, fix
    assert glitches >= 2, glitches
    assert max(h) < 0.3, max(h)
    assert not texts_with(gcs, "Position jumped|failsafe"), gcs.texts


def test_a_failed_pressure_sensor_surfaces_without_depth_control(stack, tmp_path):
    truth, stats = tmp_path / "truth.csv", tmp_path / "stats.json"
    scenario = write_scenario(tmp_path, "pressure", base="realistic_pressure_failure.toml")
    plant, ap, gcs = stack(scenario, plant_args=("--speed", str(SPEED), "--truth", str(truth)),
                           autopilot_args=("--stats", str(stats)), config=patient(tmp_path))
    arm_when_ready(gcs)
    t_hold = dive(gcs, 2.0)
    assert t_hold < 29.0, t_hold
    lost = gcs.wait("STATUSTEXT", lambda s: s.text.startswith("Depth sensor error"), timeout=40 / SPEED + 20)
    assert lost.severity == M.MAV_SEVERITY_CRITICAL, lost
    acted = gcs.wait("STATUSTEXT", lambda s: "Depth failsafe: POSHOLD needs the depth: SURFACE" in s.text)
    t_acted = gcs.sim_time()
    gcs.wait("HEARTBEAT", lambda h: h.custom_mode == 9)
    gcs.wait_sim_time(t_acted + 20.0)
    assert gcs.wait("HEARTBEAT").base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    plant.stop()
    assert not declarations(gcs), gcs.texts  # the detector on, no thruster fault
    counts = stats_of(ap, stats)
    pressure = dict(counts["kinds"])["pressure"]
    rows = truth_rows(truth, t_acted, t_acted + 20.0)
    surfaced = next((r[0] for r in rows if r[3] <= 0.05), None)
    print(f"{lost.text} / {acted.text} at {t_acted:.1f} s; truth depth {rows[0][3]:.2f} m, at the surface "
          f"at {surfaced} s; pressure {json.dumps(pressure)}; failsafes {counts['failsafes']}")
    assert 30.9 <= t_acted <= 33.0, t_acted
    assert surfaced is not None and surfaced - t_acted < 15.0, rows[-1]
    assert dict(pressure["wire_refused"]).get("not_finite", 0) > 100, pressure
    assert counts["failsafes"]["depth_lost"] == 1, counts
