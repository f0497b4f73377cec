"""RTL (custom mode 6) over real sockets against plant-sim: refused with its reason
before there is a home; MAV_CMD_NAV_RETURN_TO_LAUNCH from 5 m away at 2 m depth brings
the vehicle back level at depth, then up to the surface at home, by plant-sim's ground
truth."""

import math
import time

from conftest import MODES
from missions import truth_rows
from pymavlink import mavutil

ML = mavutil.mavlink
RTL = MODES["RTL"]
SPEED = 5.0  # lockstep paced at 5x real time
AWAY = (5.0, 0.0, 2.0)  # m, NED: where GUIDED takes the vehicle first
XYZ_ONLY = 0b0000_1101_1111_1000  # position used; velocity, acceleration, yaw, yaw rate ignored


def test_rtl_before_any_home_is_refused_with_the_reason(stack):
    _, _, gcs = stack()
    gcs.wait_sim_time(0.5)
    ack = gcs.command(ML.MAV_CMD_DO_SET_MODE, ML.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, RTL)
    assert ack.result == ML.MAV_RESULT_DENIED
    gcs.wait("STATUSTEXT", lambda t: "Mode change denied: no home to return to" in t.text)
    # COMMAND_INT's NAV_RETURN_TO_LAUNCH likewise.
    gcs.send("command_int", 1, 1, ML.MAV_FRAME_GLOBAL, ML.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    ack = gcs.wait("COMMAND_ACK", lambda a: a.command == ML.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    assert ack.result == ML.MAV_RESULT_DENIED
    gcs.wait("STATUSTEXT", lambda t: "Return to launch denied: no home to return to" in t.text)
    hb = gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1)
    assert hb.custom_mode == MODES["MANUAL"], "nothing changed"


def test_return_to_launch_flies_home_at_depth_then_surfaces(stack, tmp_path):
    truth = tmp_path / "truth.csv"
    plant, _, gcs = stack(plant_args=("--speed", str(SPEED), "--truth", str(truth)))
    gcs.wait_sim_time(2.0)
    gcs.arm()  # home: where the vehicle is now
    home = gcs.wait("HOME_POSITION")
    home_xy = (home.x, home.y)
    assert gcs.set_mode("GUIDED").result == ML.MAV_RESULT_ACCEPTED
    # A stream, as a GUIDED ground station sends it (one setpoint goes stale after
    # SP_TIMEOUT), until the vehicle is there.
    deadline = time.time() + 60
    while time.time() < deadline:
        gcs.send("set_position_target_local_ned", 0, 1, 1, ML.MAV_FRAME_LOCAL_NED, XYZ_ONLY, *AWAY, 0, 0, 0, 0, 0, 0, 0, 0)
        p = gcs.wait("LOCAL_POSITION_NED")
        if math.dist((p.x, p.y, p.z), AWAY) < 0.1:
            break
    else:
        raise AssertionError(f"GUIDED did not reach {AWAY}: {p}")
    t_rtl = gcs.sim_time()
    ack = gcs.command(ML.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    assert ack.result == ML.MAV_RESULT_ACCEPTED
    assert gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1).custom_mode == RTL
    gcs.wait("STATUSTEXT", lambda t: t.text == "RTL: home reached, on the surface", timeout=60)
    t_home = gcs.sim_time()
    gcs.wait_sim_time(t_home + 3.0)
    hb = gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1)
    assert hb.custom_mode == RTL, "it holds there in RTL"
    plant.stop()
    rows = truth_rows(truth, t_rtl, t_home + 3.0)
    away = [r for r in rows if math.dist(r[1:3], home_xy) > 0.5]
    worst_level = max(abs(r[3] - AWAY[2]) for r in away)
    end = rows[-1]
    off = math.dist(end[1:3], home_xy)
    print(f"RTL at {t_rtl:.1f} s, home reached at {t_home:.1f} s; depth change on the way {worst_level:.3f} m, "
          f"end {off:.3f} m from home, {end[3]:.3f} m deep")
    assert away and worst_level < 0.15, "level at depth on the way"
    assert off < 0.5 and end[3] < 0.3, end
