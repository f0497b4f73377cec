"""Legs within the thrust the vehicle has left (issue 11), over real sockets against
plant-sim: pymavlink dives the vectored frame in calm water with the fault detector's
probe on, plant-sim switches a vertical thruster off during the descent (scenario
fault), the detector declares it, and the daemon says how fast legs can now be flown. A
mission with a climbing leg is then flown in AUTO: the climb is no faster than said,
and the largest cross-track error from plant-sim's ground truth stays within the
calm-water bound, 0.1 m."""

import math
import re
import time

from conftest import write_scenario
from missions import local_position, truth_rows, upload
from pymavlink import mavutil
from test_turns import BOUND, SWITCH_SLACK, global_item, segment_distance

M = mavutil.mavlink
SPEED = 5.0  # lockstep pacing: the detector's probe and the slow climb at 5x real time
FAULT = '\n[[faults]]\nkind = "loss"\nthruster = 6\nfraction = 1.0\nstart = 4.0\n'
REACH = re.compile(r"Legs now up to ([\d.]+) m/s, climb ([\d.]+), descent ([\d.]+)")


def fly(stack, tmp_path, config=None):
    """The dive, the fault, the said reach and the mission flown: (reach, legs, rows)."""
    truth = tmp_path / "truth.csv"
    scenario = write_scenario(tmp_path, "calm_fault", base="dive.toml", replace=[("seed = 1\n", "seed = 1\n" + FAULT)])
    plant, _, gcs = stack(scenario, config=config, plant_args=("--speed", str(SPEED), "--truth", str(truth)))
    assert abs(gcs.set_param("FD_PROBE", 8.0).param_value - 8.0) < 1e-6
    items = [global_item(3.0, 0.0, 2.0), global_item(4.0, 0.0, 0.8)]
    assert upload(gcs, items).type == M.MAV_MISSION_ACCEPTED
    gcs.wait_sim_time(2.0)
    gcs.arm()
    assert gcs.set_mode("ALT_HOLD").result == M.MAV_RESULT_ACCEPTED
    gcs.send("set_position_target_local_ned", 0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0b0000101111111011,
             0, 0, 2.0, 0, 0, 0, 0, 0, 0, 0.0, 0)
    gcs.wait_sim_time(8.0)
    assert gcs.set_mode("POSHOLD").result == M.MAV_RESULT_ACCEPTED
    gcs.wait_sim_time(12.0)
    said = [t for t in gcs.texts if REACH.match(t)]
    assert said, gcs.texts
    reach = [float(g) for g in REACH.match(said[-1]).groups()]
    print(f"{[t for t in gcs.texts if t.startswith('Thruster')]}; reach {reach}")
    t_auto = gcs.sim_time()
    assert gcs.set_mode("AUTO").result == M.MAV_RESULT_ACCEPTED
    switches, t_now = [t_auto], t_auto
    deadline = time.time() + 150.0 / SPEED + 30
    while time.time() < deadline:
        m = gcs.wait(["MISSION_ITEM_REACHED", "LOCAL_POSITION_NED", "STATUSTEXT"], timeout=10)
        if m.get_type() == "LOCAL_POSITION_NED":
            t_now = m.time_boot_ms / 1000.0
        elif m.get_type() == "MISSION_ITEM_REACHED" and len(switches) == m.seq:
            switches.append(t_now)
        elif m.get_type() == "STATUSTEXT" and "Mission complete" in m.text:
            break
    t_done = gcs.sim_time()
    plant.stop()
    assert len(switches) == 3, f"items reached at {switches[1:]}: {gcs.texts[-8:]}"
    rows = truth_rows(truth, t_auto, t_done)
    path = [rows[0][1:]] + [local_position(it) for it in items]
    return reach, switches, path, rows


def test_a_climb_after_a_vertical_thruster_loss_keeps_to_the_thrust_and_the_line(stack, tmp_path):
    reach, switches, path, rows = fly(stack, tmp_path)
    healthy_climb = 0.15  # m/s: below the healthy frame's reach up (docs/guidance.md)
    assert 0.0 < reach[1] < healthy_climb, reach
    worst = 0.0
    for t, *p in rows:
        k = 0 if t < switches[1] else 1
        legs = {0, 1} if abs(t - switches[1]) <= SWITCH_SLACK else {k}
        worst = max(worst, min(segment_distance(path[j], path[j + 1], p) for j in legs))
    climb = [r for r in rows if switches[1] <= r[0] <= switches[2]]
    rates = [(a[3] - b[3]) / (b[0] - a[0]) for a, b in zip(climb[::100], climb[100::100]) if b[0] > a[0]]
    top = max(rates)
    took = switches[2] - switches[1]
    print(f"climbing leg: {took:.1f} s, fastest climb {top:.3f} m/s (said {reach[1]} m/s); "
          f"largest cross-track error {worst:.3f} m (bound {BOUND} m)")
    assert top <= reach[1] * 1.2 + 0.005, (top, reach)
    assert worst <= BOUND, worst
    assert math.dist(rows[-1][1:], path[-1]) < 0.3, (rows[-1], path[-1])
