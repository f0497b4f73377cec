"""GUIDED targets as pilots expect them, over real sockets against plant-sim, judged on
its ground truth: one position target is flown along the straight line and held (no
stream needed); a velocity stream that stops is held after SP_TIMEOUT; MAV_CMD_DO_REPOSITION
and SET_POSITION_TARGET_GLOBAL_INT put their place about the origin (depth = -altitude);
MAV_CMD_NAV_LOITER_UNLIM holds position."""

import math

from conftest import MODES
from missions import truth_rows
from pymavlink import mavutil

ML = mavutil.mavlink
SPEED = 10.0  # lockstep paced at 10x real time
XYZ_ONLY = 0b0000_1101_1111_1000  # position used; velocity, acceleration, yaw, yaw rate ignored
VEL_ONLY = 0b0000_1101_1100_0111  # velocity used; position, acceleration, yaw, yaw rate ignored
ORIGIN = (43.2950, 5.3700)  # config/autopilot.toml's [mission] origin
R = 6378137.0  # the daemon's flat earth about the origin


def place(north, east):
    """Latitude and longitude (deg) `north`, `east` (m) of the origin."""
    lat = ORIGIN[0] + math.degrees(north / R)
    lon = ORIGIN[1] + math.degrees(east / (R * math.cos(math.radians(ORIGIN[0]))))
    return lat, lon


def guided_at_rest(stack, tmp_path, speed=SPEED):
    truth = tmp_path / "truth.csv"
    plant, ap, gcs = stack(plant_args=("--speed", str(speed), "--truth", str(truth)))
    gcs.wait_sim_time(2.0)
    gcs.arm()
    assert gcs.set_mode("GUIDED").result == ML.MAV_RESULT_ACCEPTED
    p = gcs.wait("LOCAL_POSITION_NED")
    return plant, gcs, truth, (p.x, p.y, p.z)


def off_line(a, b, p):
    """Distance (m) of point p from the segment a-b."""
    d = [b[i] - a[i] for i in range(3)]
    n2 = sum(c * c for c in d)
    k = max(0.0, min(1.0, sum((p[i] - a[i]) * d[i] for i in range(3)) / n2))
    return math.dist(p, [a[i] + k * d[i] for i in range(3)])


def test_one_position_target_is_flown_straight_and_held(stack, tmp_path):
    plant, gcs, truth, start = guided_at_rest(stack, tmp_path)
    # 3 m north, 4 m east: 5 m away, at 1 m depth. Sent once.
    goal = (start[0] + 3.0, start[1] + 4.0, 1.0)
    t0 = gcs.sim_time()
    gcs.send("set_position_target_local_ned", 0, 1, 1, ML.MAV_FRAME_LOCAL_NED, XYZ_ONLY, *goal, 0, 0, 0, 0, 0, 0, 0, 0)
    gcs.wait_sim_time(t0 + 30.0)
    plant.stop()
    assert not [t for t in gcs.texts if "stale" in t], gcs.texts
    rows = truth_rows(truth, t0, t0 + 30.0)
    worst_line = max(off_line(start, goal, r[1:4]) for r in rows)
    held = [math.dist(r[1:4], goal) for r in rows if r[0] >= t0 + 20.0]
    arrived = next(r[0] for r in rows if math.dist(r[1:4], goal) < 0.1) - t0
    print(f"5 m target: within 0.1 m after {arrived:.1f} s, largest distance from the line {worst_line:.3f} m, "
          f"held within {max(held):.3f} m over the last 10 s")
    assert worst_line < 0.15, "flown along the straight line"
    assert max(held) < 0.1, "arrived and stays there"


def test_a_velocity_stream_that_stops_is_held_after_sp_timeout(stack, tmp_path):
    # Paced at 2x: at 10x, 1 s of SP_TIMEOUT is 0.1 s of wall time, and a loaded machine
    # that stalls this script that long makes a real gap in the stream, which the
    # daemon rightly reports before the stream's end.
    plant, gcs, truth, start = guided_at_rest(stack, tmp_path, speed=2.0)
    t0 = gcs.sim_time()
    # The last setpoint goes out after the estimate of t_stop is read, so the daemon
    # gets it at t_stop or later (later when this script lags the stream it reads).
    t_stop = t0
    while (t := gcs.sim_time()) < t0 + 4.0:
        gcs.send("set_position_target_local_ned", 0, 1, 1, ML.MAV_FRAME_LOCAL_NED, VEL_ONLY, 0, 0, 0, 0.3, 0, 0, 0, 0, 0, 0, 0)
        t_stop = t
    gcs.wait("STATUSTEXT", lambda t: "Setpoint stream stale: holding position" in t.text, timeout=20)
    t_stale = gcs.sim_time()
    gcs.wait_sim_time(t_stale + 10.0)
    plant.stop()
    rows = truth_rows(truth, t0, t_stale + 10.0)
    moved = rows[-1][1] - start[0]
    late = [r for r in rows if r[0] >= t_stale + 5.0]
    drift = max(math.dist(r[1:4], late[0][1:4]) for r in late)
    print(f"stream stopped at {t_stop:.2f} s, stale at {t_stale:.2f} s; moved {moved:.2f} m north, "
          f"then held within {drift:.3f} m")
    assert 0.9 <= t_stale - t_stop <= 1.5, "SP_TIMEOUT (1 s) after the last one"
    assert moved > 0.5, "the stream moved it"
    assert drift < 0.05, "held"


def test_do_reposition_and_global_targets_arrive_about_the_origin(stack, tmp_path):
    truth = tmp_path / "truth.csv"
    plant, _, gcs = stack(plant_args=("--speed", str(SPEED), "--truth", str(truth)))
    gcs.wait_sim_time(2.0)
    gcs.arm()
    assert gcs.set_mode("POSHOLD").result == ML.MAV_RESULT_ACCEPTED
    lat, lon = place(3.0, -2.0)
    x, y = round(lat * 1e7), round(lon * 1e7)

    def reposition(flags, frame=ML.MAV_FRAME_GLOBAL, alt=-1.5):
        gcs.send("command_int", 1, 1, frame, ML.MAV_CMD_DO_REPOSITION, 0, 0, -1, flags, 0, math.nan, x, y, alt)
        return gcs.wait("COMMAND_ACK", lambda a: a.command == ML.MAV_CMD_DO_REPOSITION).result

    # Refusals, each with its reason, and no mode change.
    assert reposition(0) == ML.MAV_RESULT_DENIED
    gcs.wait("STATUSTEXT", lambda t: "DO_REPOSITION denied: not in GUIDED" in t.text)
    assert reposition(1, frame=ML.MAV_FRAME_GLOBAL_TERRAIN_ALT) == ML.MAV_RESULT_DENIED
    gcs.wait("STATUSTEXT", lambda t: "DO_REPOSITION denied: frame 10 is not read" in t.text)
    assert reposition(1, alt=5.0) == ML.MAV_RESULT_DENIED
    gcs.wait("STATUSTEXT", lambda t: "DO_REPOSITION denied: depth -5 m is outside" in t.text)
    assert gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1).custom_mode == MODES["POSHOLD"]
    # QGroundControl's "Go to location": COMMAND_INT, MAV_FRAME_GLOBAL, CHANGE_MODE, yaw NaN.
    t0 = gcs.sim_time()
    assert reposition(1) == ML.MAV_RESULT_ACCEPTED
    assert gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1).custom_mode == MODES["GUIDED"]
    gcs.wait_sim_time(t0 + 20.0)
    # ArduPilot's SET_POSITION_TARGET_GLOBAL_INT: 2 m south, 3 m east of the origin, 2.5 m deep.
    lat2, lon2 = place(-2.0, 3.0)
    t1 = gcs.sim_time()
    gcs.send("set_position_target_global_int", 0, 1, 1, ML.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, XYZ_ONLY,
             round(lat2 * 1e7), round(lon2 * 1e7), -2.5, 0, 0, 0, 0, 0, 0, 0, 0)
    gcs.wait_sim_time(t1 + 20.0)
    plant.stop()
    first = truth_rows(truth, t1 - 3.0, t1)
    second = truth_rows(truth, t1 + 17.0, t1 + 20.0)
    e1 = max(math.dist(r[1:4], (3.0, -2.0, 1.5)) for r in first)
    e2 = max(math.dist(r[1:4], (-2.0, 3.0, 2.5)) for r in second)
    print(f"DO_REPOSITION arrival within {e1:.3f} m of (3, -2, 1.5), SET_POSITION_TARGET_GLOBAL_INT within "
          f"{e2:.3f} m of (-2, 3, 2.5)")
    assert e1 < 0.1 and e2 < 0.1


def test_nav_loiter_unlim_holds_position(stack, tmp_path):
    plant, gcs, truth, start = guided_at_rest(stack, tmp_path)
    goal = (start[0] + 4.0, start[1], 1.0)
    gcs.send("set_position_target_local_ned", 0, 1, 1, ML.MAV_FRAME_LOCAL_NED, XYZ_ONLY, *goal, 0, 0, 0, 0, 0, 0, 0, 0)
    gcs.wait_sim_time(gcs.sim_time() + 5.0)
    ack = gcs.command(ML.MAV_CMD_NAV_LOITER_UNLIM)
    assert ack.result == ML.MAV_RESULT_ACCEPTED
    assert gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1).custom_mode == MODES["POSHOLD"]
    t0 = gcs.sim_time()
    gcs.wait_sim_time(t0 + 15.0)
    plant.stop()
    rows = truth_rows(truth, t0 + 8.0, t0 + 15.0)
    drift = max(math.dist(r[1:4], rows[0][1:4]) for r in rows)
    short = math.dist(rows[-1][1:4], goal)
    print(f"NAV_LOITER_UNLIM: held within {drift:.3f} m, {short:.2f} m short of the GUIDED target")
    assert drift < 0.05 and short > 1.0, "it holds where it was, not at the target"


def test_qgroundcontrols_go_to_location_guided_item(stack, tmp_path):
    """QGroundControl's "Go to location" for an ArduSub vehicle: GUIDED, then a legacy
    MISSION_ITEM with current = 2 (NAV_WAYPOINT, GLOBAL_RELATIVE_ALT, float degrees, z the
    current depth as a negative altitude), answered MISSION_ACK (docs/notes-qgc-research.md)."""
    truth = tmp_path / "truth.csv"
    plant, _, gcs = stack(plant_args=("--speed", str(SPEED), "--truth", str(truth)))
    gcs.wait_sim_time(2.0)
    gcs.arm()
    lat, lon = place(-3.0, 1.0)

    def go_to():
        gcs.send("mission_item", 1, 1, 0, ML.MAV_FRAME_GLOBAL_RELATIVE_ALT, ML.MAV_CMD_NAV_WAYPOINT, 2, 1,
                 0, 0, 0, 0, lat, lon, -1.0)
        return gcs.wait("MISSION_ACK").type

    assert go_to() == ML.MAV_MISSION_ERROR, "outside GUIDED"
    gcs.wait("STATUSTEXT", lambda t: "Guided item refused: not in GUIDED" in t.text)
    assert gcs.set_mode("GUIDED").result == ML.MAV_RESULT_ACCEPTED
    t0 = gcs.sim_time()
    assert go_to() == ML.MAV_MISSION_ACCEPTED
    gcs.wait_sim_time(t0 + 20.0)
    plant.stop()
    rows = truth_rows(truth, t0 + 17.0, t0 + 20.0)
    # MISSION_ITEM carries the place in float32 degrees: about 0.4 m here.
    err = max(math.dist(r[1:4], (-3.0, 1.0, 1.0)) for r in rows)
    print(f"guided item: arrived within {err:.3f} m of (-3, 1, 1)")
    assert err < 0.5
