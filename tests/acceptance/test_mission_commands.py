"""Mission commands that take effect, over real sockets against plant-sim, judged on its
ground truth: MAV_CMD_DO_CHANGE_SPEED in AUTO changes the speed of the leg in progress;
a NAV_LOITER_TURNS item is flown as circles of its radius about its position at its
depth; a NAV_LAND item with a position goes there first, level, then surfaces."""

import math
import re

from missions import truth_rows, upload
from pymavlink import mavutil

M = mavutil.mavlink
SPEED = 10.0  # lockstep paced at 10x real time
WP = dict(frame=M.MAV_FRAME_LOCAL_NED, command=M.MAV_CMD_NAV_WAYPOINT, current=0, autocontinue=1,
          params=[0.0, 0.3, 0.0, math.nan], z=1.0)


def at(x, y, z=1.0, **kw):
    """A MAV_FRAME_LOCAL_NED item at north `x`, east `y` (m; 1e-4 m on the wire), depth `z`."""
    return dict(WP, x=round(x * 1e4), y=round(y * 1e4), z=z, **kw)


def start_auto(stack, tmp_path, items):
    truth = tmp_path / "truth.csv"
    plant, _, gcs = stack(plant_args=("--speed", str(SPEED), "--truth", str(truth)))
    assert upload(gcs, items).type == M.MAV_MISSION_ACCEPTED
    gcs.wait_sim_time(2.0)
    gcs.arm()
    assert gcs.set_mode("AUTO").result == M.MAV_RESULT_ACCEPTED
    return plant, gcs, truth


def reached(gcs, seq, timeout=60.0):
    gcs.wait("MISSION_ITEM_REACHED", lambda r: r.seq == seq, timeout=timeout)
    return gcs.sim_time()


def speed_over(rows, t0, t1):
    """Mean horizontal speed (m/s) of the truth over [t0, t1]."""
    a = min(rows, key=lambda r: abs(r[0] - t0))
    b = min(rows, key=lambda r: abs(r[0] - t1))
    return math.dist(a[1:3], b[1:3]) / (b[0] - a[0])


def test_do_change_speed_in_auto_changes_the_leg_in_progress(stack, tmp_path):
    # 1 m deep first, then 25 m north at WP_SPEED (0.5 m/s).
    plant, gcs, truth = start_auto(stack, tmp_path, [at(0.0, 0.0), at(25.0, 0.0)])
    t1 = reached(gcs, 1)
    gcs.wait_sim_time(t1 + 12.0)  # cruising at WP_SPEED
    t_cmd = gcs.sim_time()
    ack = gcs.command(M.MAV_CMD_DO_CHANGE_SPEED, 1, 0.8, -1)
    assert ack.result == M.MAV_RESULT_ACCEPTED, gcs.wait("STATUSTEXT", lambda t: "denied" in t.text).text
    said = gcs.wait("STATUSTEXT", lambda t: "Mission horizontal speed 0.8 m/s" in t.text).text
    # Flown within what the thrust holds (docs/guidance.md): the text says at what.
    flown = float(re.search(r"flown at up to ([\d.]+)", said).group(1)) if "flown at" in said else 0.8
    # Above the vehicle's top speed (0.917 m/s): DENIED with the reason, the leg goes on.
    assert gcs.command(M.MAV_CMD_DO_CHANGE_SPEED, 1, 50.0, -1).result == M.MAV_RESULT_DENIED
    gcs.wait("STATUSTEXT", lambda t: "DO_CHANGE_SPEED denied: 50 m/s is above the top horizontal speed" in t.text)
    gcs.wait_sim_time(t_cmd + 12.0)
    plant.stop()
    rows = truth_rows(truth, t1, t_cmd + 12.0)
    before = speed_over(rows, t_cmd - 6.0, t_cmd)
    after = speed_over(rows, t_cmd + 6.0, t_cmd + 12.0)
    print(f"leg speed {before:.3f} m/s before DO_CHANGE_SPEED 0.8, {after:.3f} m/s after ({said!r})")
    assert 0.5 < flown <= 0.8, said
    assert abs(before - 0.5) < 0.03 and abs(after - flown) < 0.04


def test_nav_loiter_turns_flies_its_circles(stack, tmp_path):
    # One turn of 2 m radius, counter-clockwise, about (4, 0) at 1.5 m depth.
    turns = at(4.0, 0.0, 1.5, command=M.MAV_CMD_NAV_LOITER_TURNS, params=[1.0, 0.0, -2.0, 0.0])
    plant, gcs, truth = start_auto(stack, tmp_path, [at(0.0, 0.0), turns, at(0.0, 0.0)])
    t1 = reached(gcs, 1)
    t2 = reached(gcs, 2, timeout=120.0)
    plant.stop()
    rows = truth_rows(truth, t1, t2)
    circling = [r for r in rows if abs(math.dist(r[1:3], (4.0, 0.0)) - 2.0) < 0.1]
    t_on = circling[0][0]
    on = [r for r in rows if r[0] >= t_on + 0.5]
    radius = [math.dist(r[1:3], (4.0, 0.0)) for r in on]
    swept, last = 0.0, None
    for r in on:
        a = math.atan2(r[2], r[1] - 4.0)
        if last is not None:
            swept += (a - last + math.pi) % (2 * math.pi) - math.pi
        last = a
    depth = max(abs(r[3] - 1.5) for r in on)
    print(f"NAV_LOITER_TURNS: radius {min(radius):.3f}..{max(radius):.3f} m, swept {math.degrees(swept):.0f} deg, "
          f"depth within {depth:.3f} m, {t2 - t_on:.1f} s on the circle")
    assert max(abs(r - 2.0) for r in radius) < 0.1
    assert abs(swept + 2 * math.pi) < 0.3, "one turn counter-clockwise"
    assert depth < 0.1


def test_a_loiter_turns_of_no_radius_is_refused_at_upload(stack):
    _, _, gcs = stack()
    bad = at(4.0, 0.0, 1.5, command=M.MAV_CMD_NAV_LOITER_TURNS, params=[1.0, 0.0, 0.0, 0.0])
    assert upload(gcs, [at(0.0, 0.0), bad]).type == M.MAV_MISSION_INVALID_PARAM3
    gcs.wait("STATUSTEXT", lambda t: "Mission upload refused at item 2" in t.text and "InvalidParam3" in t.text)


def test_nav_land_with_a_position_goes_there_first(stack, tmp_path):
    land = at(5.0, 3.0, 0.0, command=M.MAV_CMD_NAV_LAND, params=[0.0, 0.0, 0.0, math.nan])
    plant, gcs, truth = start_auto(stack, tmp_path, [at(0.0, 0.0, 2.0), land])
    t1 = reached(gcs, 1)
    t2 = reached(gcs, 2, timeout=60.0)
    plant.stop()
    rows = truth_rows(truth, t1, t2)
    away = [r for r in rows if math.dist(r[1:3], (5.0, 3.0)) > 0.3]
    end = rows[-1]
    print(f"NAV_LAND: depth on the way {min(r[3] for r in away):.3f}..{max(r[3] for r in away):.3f} m, "
          f"surfaced {math.dist(end[1:3], (5.0, 3.0)):.3f} m from (5, 3), {end[3]:.3f} m deep")
    assert max(abs(r[3] - 2.0) for r in away) < 0.1, "level at depth on the way"
    assert math.dist(end[1:3], (5.0, 3.0)) < 0.1 and end[3] < 0.35
