"""The sticks in the hold modes, as an ArduSub pilot flies them, over real sockets against
plant-sim (lockstep paced at real time, so that MANUAL_CONTROL's wall-time stream and
the vehicle's time agree), judged on plant-sim's ground truth.

* ALT_HOLD: full-down throttle for 2 s moves the depth by PILOT_SPEED_DN times the time
  the stick was held (the ramp to the rate and the stop after the release are the same
  profile, so what the first loses the second gives back), then the depth holds.
* POSHOLD: the yaw stick turns the heading, which then holds; the surge stick moves the
  vehicle along that heading by PILOT_SPEED times the time held, then it holds there.

Rate times time held is exact once the stick is held longer than the ramp to the rate
(2 sqrt(rate / REF_JERK) below PILOT_ACCEL_Z: 1.3 s at 20 cm/s, 2 s at 50 cm/s); a
shorter one moves it further, its ramp going on after the release.

Tolerances. The rate is judged on the truth's speed (body w, u) over the stick's last
0.3 s, the ramp and the controller's overshoot (8 % at 0.2 s after the ramp) over:
within 3 %. The distance is judged against the rate times the time held, in
vehicle time, read from LOCAL_POSITION_NED (50 Hz) just before the first stick and just
before the neutral one: on this 2-core machine, shared, plant-sim's pacing falls behind
and catches up in bursts, and the stamps jump by up to 0.1 s (measured: 20 ms apart,
then 100 ms), so the time held is known to 0.12 s, i.e. 2.4 cm at 20 cm/s and 6 cm at
50 cm/s, plus 1 cm for the vehicle's own error. The hold is judged from 2 s after the
release, when the stop's ramp (1.3 s at 20 cm/s, 2 s at 50 cm/s with REF_JERK
0.5 m/s^3) is over, over 5 s: within 2 cm in depth, 3 cm in position."""

import math
import time
from statistics import mean

from pymavlink import mavutil

ML = mavutil.mavlink
NEUTRAL = dict(x=0, y=0, z=500, r=0)  # MANUAL_CONTROL: z 0..1000 with 500 neutral, 1000 up
RATE_HZ = 20  # the stick stream


def param(gcs, name):
    gcs.send("param_request_read", 1, 1, name.encode(), -1)
    return gcs.wait("PARAM_VALUE", lambda p: p.param_id == name).param_value


def latest_time(gcs, t=None):
    """Vehicle time (s) of the newest LOCAL_POSITION_NED (else `t`), the ones waiting
    read through: unread, the socket's buffer fills in about 2 s and then drops the
    newest."""
    while (m := gcs.m.recv_match(type="LOCAL_POSITION_NED", blocking=False)) is not None:
        t = m.time_boot_ms / 1000.0
    return t


def stick(gcs, seconds, **axes):
    """MANUAL_CONTROL with `axes` at RATE_HZ for `seconds` of wall time, then neutral;
    the vehicle times (s) just before the first and just before the neutral one."""
    s = {**NEUTRAL, **axes}
    t0 = latest_time(gcs) or gcs.sim_time()
    t1, end = t0, time.time() + seconds
    while time.time() < end:
        gcs.send("manual_control", 1, s["x"], s["y"], s["z"], s["r"], 0)
        time.sleep(1.0 / RATE_HZ)
        t1 = latest_time(gcs, t1)
    t1 = latest_time(gcs, t1)
    gcs.send("manual_control", 1, *NEUTRAL.values(), 0)
    return t0, t1


def truth(path, t0, t1):
    """Truth rows (t, x, y, z, psi, u, v, w, r) within [t0, t1]."""
    with path.open() as f:
        next(f)
        rows = [[float(c) for c in line.split(",")[:9]] for line in f]
    return [r for r in rows if t0 <= r[0] <= t1]


def truth_at(path, t):
    """The truth row nearest `t`."""
    return min(truth(path, t - 0.01, t + 0.01), key=lambda r: abs(r[0] - t))


SLACK = 0.12  # s: how well the time held is known (see the module's docstring)


def armed_in(stack, tmp_path, mode, settle):
    csv = tmp_path / "truth.csv"
    plant, _, gcs = stack(plant_args=("--speed", "1", "--truth", str(csv)))
    gcs.interval(ML.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 50)
    gcs.wait_sim_time(1.5)
    gcs.arm()
    assert gcs.set_mode(mode).result == ML.MAV_RESULT_ACCEPTED
    gcs.wait_sim_time(gcs.sim_time() + settle)
    return plant, gcs, csv


def test_alt_hold_throttle_moves_the_depth_at_pilot_speed_dn_and_holds(stack, tmp_path):
    plant, gcs, csv = armed_in(stack, tmp_path, "ALT_HOLD", 3.0)
    up, down = param(gcs, "PILOT_SPEED_UP"), param(gcs, "PILOT_SPEED_DN")
    rate = (down or up) / 100.0  # PILOT_SPEED_DN, 0 = PILOT_SPEED_UP's; cm/s
    t0, t1 = stick(gcs, 2.0, z=0)  # full down
    gcs.wait_sim_time(t1 + 7.0)
    plant.stop()
    start = truth_at(csv, t0)
    speed = mean(r[7] for r in truth(csv, t1 - 0.3, t1))
    hold = truth(csv, t1 + 2.0, t1 + 7.0)
    moved = hold[0][3] - start[3]
    expected = rate * (t1 - t0)
    spread = max(r[3] for r in hold) - min(r[3] for r in hold)
    drift = max(math.dist(r[1:3], start[1:3]) for r in hold)
    print(f"ALT_HOLD full down for {t1 - t0:.3f} s at {rate:.2f} m/s: descending at {speed:.4f} m/s, depth "
          f"{moved:.4f} m (expected {expected:.4f} m), then within {spread * 1000:.1f} mm over 5 s; "
          f"{drift * 1000:.1f} mm horizontally")
    assert abs(speed - rate) < 0.03 * rate, "at PILOT_SPEED_DN"
    assert abs(moved - expected) < rate * SLACK + 0.01, "PILOT_SPEED_DN times the time held"
    assert spread < 0.02, "then held"


def test_poshold_yaw_then_forward_stick_moves_along_the_heading_and_holds(stack, tmp_path):
    plant, gcs, csv = armed_in(stack, tmp_path, "POSHOLD", 2.0)
    rate = param(gcs, "PILOT_SPEED") / 100.0  # cm/s
    ty0, ty1 = stick(gcs, 1.5, r=1000)  # full yaw right
    gcs.wait_sim_time(ty1 + 3.0)
    t0, t1 = stick(gcs, 3.0, x=1000)  # full forward, longer than the 2 s ramp to 50 cm/s
    gcs.wait_sim_time(t1 + 7.0)
    plant.stop()
    before, start = truth_at(csv, ty0), truth_at(csv, t0)
    turned = start[4] - before[4]
    speed = mean(r[5] for r in truth(csv, t1 - 0.3, t1))
    hold = truth(csv, t1 + 2.0, t1 + 7.0)
    dn, de = hold[0][1] - start[1], hold[0][2] - start[2]
    moved, bearing = math.hypot(dn, de), math.atan2(de, dn)
    expected = rate * (t1 - t0)
    spread = max(math.dist(r[1:4], hold[0][1:4]) for r in hold)
    rows = truth(csv, t0, t1 + 7.0)
    heading = max(abs(math.remainder(r[4] - start[4], math.tau)) for r in rows)
    depth = max(abs(r[3] - start[3]) for r in rows)
    print(f"POSHOLD: yaw stick {ty1 - ty0:.2f} s turned {math.degrees(turned):.1f} deg; forward "
          f"{t1 - t0:.3f} s at {rate:.2f} m/s: surging at {speed:.4f} m/s, moved {moved:.4f} m (expected "
          f"{expected:.4f} m) toward {math.degrees(bearing):.2f} deg, heading {math.degrees(start[4]):.2f} deg "
          f"(kept within {math.degrees(heading):.2f} deg, depth within {depth * 1000:.1f} mm); then within "
          f"{spread * 1000:.1f} mm over 5 s")
    assert turned > math.radians(20), "the yaw stick turned it"
    assert abs(math.remainder(bearing - start[4], math.tau)) < math.radians(3), "along the heading"
    assert heading < math.radians(2) and depth < 0.02, "heading and depth held meanwhile"
    assert abs(speed - rate) < 0.03 * rate, "at PILOT_SPEED"
    assert abs(moved - expected) < rate * SLACK + 0.01, "PILOT_SPEED times the time held"
    assert spread < 0.03, "then held"
