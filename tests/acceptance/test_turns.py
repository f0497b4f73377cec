"""A sharp turn into a climbing diagonal leg (issue 11), over real sockets against
plant-sim: pymavlink uploads a two-leg mission (north 4 m while diving to 2 m, then a
160-degree turn into a leg that climbs 1 m over 5 m horizontally, the heading following
the track), arms, flies it in AUTO, and checks the largest cross-track error from
plant-sim's ground truth against the calm-water bound, 0.1 m.

The error of each truth row is its distance from the leg being flown (the start point
to item 1, then item 1 to item 2), the legs switching at each MISSION_ITEM_REACHED;
within `SWITCH_SLACK` of a switch (the telemetry's time resolution) the smaller of the
two legs' distances counts. The research campaign measures the same on random missions
(`cargo run --release -p research --bin missions`, docs/guidance.md)."""

import math
import time

from missions import ORIGIN, local_position, truth_rows, upload
from pymavlink import mavutil

M = mavutil.mavlink
SPEED = 10.0  # lockstep paced at 10x real time, as the other mission tests
BOUND = 0.1  # m: the largest cross-track error allowed in calm water (issue 11)
SWITCH_SLACK = 0.3  # s of simulation time around a leg switch
EARTH_RADIUS = 6378137.0
TURN_DEG = 160.0


def global_item(north, east, depth):
    """A NAV_WAYPOINT at (north, east, depth) m from the origin, MAV_FRAME_GLOBAL_RELATIVE_ALT
    as the shipped mission files, the configured acceptance radius, facing along track."""
    lat0, lon0 = ORIGIN
    lat = lat0 + math.degrees(north / EARTH_RADIUS)
    lon = lon0 + math.degrees(east / (EARTH_RADIUS * math.cos(math.radians(lat0))))
    return dict(frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT, command=M.MAV_CMD_NAV_WAYPOINT, current=0, autocontinue=1,
                params=[0.0, 0.0, 0.0, math.nan], x=round(lat * 1e7), y=round(lon * 1e7), z=-depth)


def segment_distance(a, b, p):
    d = [b[i] - a[i] for i in range(3)]
    len2 = sum(x * x for x in d)
    s = 0.0 if len2 == 0 else max(0.0, min(1.0, sum((p[i] - a[i]) * d[i] for i in range(3)) / len2))
    return math.sqrt(sum((p[i] - a[i] - s * d[i]) ** 2 for i in range(3)))


def test_a_sharp_turn_into_a_climbing_leg_stays_on_the_line(stack, tmp_path):
    truth = tmp_path / "truth.csv"
    plant, _, gcs = stack(plant_args=("--speed", str(SPEED), "--truth", str(truth)))
    heading = math.radians(TURN_DEG)
    items = [global_item(4.0, 0.0, 2.0), global_item(4.0 + 5.0 * math.cos(heading), 5.0 * math.sin(heading), 1.0)]
    points = [local_position(it) for it in items]
    assert upload(gcs, items).type == M.MAV_MISSION_ACCEPTED
    gcs.wait_sim_time(2.0)
    gcs.arm()
    assert gcs.set_mode("POSHOLD").result == M.MAV_RESULT_ACCEPTED
    gcs.wait_sim_time(3.0)
    t_auto = gcs.sim_time()
    assert gcs.set_mode("AUTO").result == M.MAV_RESULT_ACCEPTED
    # Leg k is flown from switches[k]; a MISSION_ITEM_REACHED is dated by the latest
    # LOCAL_POSITION_NED (10 Hz of simulation time) before it.
    switches, reached, t_now = [t_auto], [], t_auto
    deadline = time.time() + 120.0 / SPEED + 30
    while time.time() < deadline:
        m = gcs.wait(["MISSION_ITEM_REACHED", "LOCAL_POSITION_NED", "HEARTBEAT"], timeout=10)
        if m.get_type() == "LOCAL_POSITION_NED":
            t_now = m.time_boot_ms / 1000.0
        elif m.get_type() == "MISSION_ITEM_REACHED":
            if m.seq not in reached:
                reached.append(m.seq)
                switches.append(t_now)
        elif m.get_srcSystem() == 1 and m.custom_mode == 16 and len(reached) == len(items):
            break  # POSHOLD at the end
    assert reached == [1, 2], reached
    gcs.wait("STATUSTEXT", lambda s: "Mission complete" in s.text)
    t_done = gcs.sim_time()
    plant.stop()
    rows = truth_rows(truth, t_auto, t_done)
    path = [rows[0][1:]] + points
    worst, t_worst = 0.0, t_auto
    for t, *p in rows:
        # The leg being flown: the last switch at or before t (the end: the last leg).
        k = min(sum(1 for s in switches if s <= t), len(items)) - 1
        e = segment_distance(path[k], path[k + 1], p)
        for j in (k - 1, k + 1):
            near = any(abs(t - s) <= SWITCH_SLACK for s in switches[1:])
            if near and 0 <= j < len(items):
                e = min(e, segment_distance(path[j], path[j + 1], p))
        if e > worst:
            worst, t_worst = e, t
    print(f"AUTO at {t_auto:.2f} s, items reached at {switches[1:]}, done at {t_done:.2f} s; "
          f"largest cross-track error {worst:.3f} m at {t_worst:.2f} s (bound {BOUND} m)")
    assert math.dist(rows[-1][1:], points[-1]) < 0.3, (rows[-1], points[-1])
    assert worst <= BOUND, f"largest cross-track error {worst:.3f} m at {t_worst:.2f} s"
