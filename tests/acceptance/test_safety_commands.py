"""Commands and setpoints that could lose the vehicle, refused over the wire: a refused
input is answered (COMMAND_ACK DENIED where the message has an ACK) with a STATUSTEXT
reason and changes nothing."""

import math
import time

from conftest import MODES
from pymavlink import mavutil

ML = mavutil.mavlink
SPEED = ("--speed", "5")  # lockstep paced at 5x real time
Z_AND_YAW = 0b0000_1011_1111_1011  # only z and yaw used


def armed(hb):
    return bool(hb.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED)


def our_heartbeat(gcs, cond=lambda h: True, timeout=5):
    return gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1 and cond(h), timeout=timeout)


def dive_to_2_m(gcs):
    """Armed in ALT_HOLD, holding 2 m deep."""
    gcs.wait_sim_time(1.5)
    gcs.arm()
    assert gcs.set_mode("ALT_HOLD").result == ML.MAV_RESULT_ACCEPTED
    gcs.send("set_position_target_local_ned", 0, 1, 1, ML.MAV_FRAME_LOCAL_NED, Z_AND_YAW, 0, 0, 2.0, 0, 0, 0, 0, 0, 0, 0, 0)
    start = gcs.sim_time()
    gcs.wait_sim_time(start + 20.0)
    assert abs(gcs.wait("LOCAL_POSITION_NED").z - 2.0) < 0.1


def test_arm_disarm_with_nan_is_denied_and_the_vehicle_stays_armed(stack):
    _, _, gcs = stack(plant_args=SPEED)
    dive_to_2_m(gcs)
    ack = gcs.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, float("nan"))
    assert ack.result == ML.MAV_RESULT_DENIED, ack
    gcs.wait("STATUSTEXT", lambda t: "ARM_DISARM denied" in t.text)
    ack = gcs.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, float("nan"))
    assert ack.result == ML.MAV_RESULT_DENIED, ack
    time.sleep(1.2)
    hb = our_heartbeat(gcs)
    assert armed(hb) and hb.custom_mode == MODES["ALT_HOLD"], hb
    assert abs(gcs.wait("LOCAL_POSITION_NED").z - 2.0) < 0.1


def test_depth_setpoints_beyond_the_vehicle_limit_are_refused(stack):
    _, _, gcs = stack(plant_args=SPEED)
    dive_to_2_m(gcs)
    for z in (1e38, 500.0):
        gcs.send("set_position_target_local_ned", 0, 1, 1, ML.MAV_FRAME_LOCAL_NED, Z_AND_YAW, 0, 0, z, 0, 0, 0, 0, 0, 0, 0, 0)
        gcs.wait("STATUSTEXT", lambda t: "Setpoint refused" in t.text)
    # Several seconds later the reference and the vehicle are still at 2 m.
    gcs.wait_sim_time(gcs.sim_time() + 10.0)
    target = gcs.wait("POSITION_TARGET_LOCAL_NED")
    assert abs(target.z - 2.0) < 0.05, target
    lp = gcs.wait("LOCAL_POSITION_NED")
    assert abs(lp.z - 2.0) < 0.1, lp
    assert armed(our_heartbeat(gcs))


def test_change_speed_beyond_the_top_speed_is_denied(stack):
    _, _, gcs = stack(plant_args=SPEED)
    ack = gcs.command(ML.MAV_CMD_DO_CHANGE_SPEED, 1, 100.0, -1)
    assert ack.result == ML.MAV_RESULT_DENIED, ack
    gcs.wait("STATUSTEXT", lambda t: "DO_CHANGE_SPEED denied" in t.text)
    assert gcs.set_param("REF_VEL_XY", 100.0).param_value == 0.5
    ack = gcs.command(ML.MAV_CMD_DO_CHANGE_SPEED, 1, 0.4, -1)
    assert ack.result == ML.MAV_RESULT_ACCEPTED, ack


def test_heartbeat_interval_is_bounded(stack):
    _, _, gcs = stack(plant_args=SPEED)
    ack = gcs.command(ML.MAV_CMD_SET_MESSAGE_INTERVAL, ML.MAVLINK_MSG_ID_HEARTBEAT, 100.0)
    assert ack.result == ML.MAV_RESULT_DENIED, ack
    gcs.wait("STATUSTEXT", lambda t: "Message interval denied" in t.text)
    ack = gcs.command(ML.MAV_CMD_SET_MESSAGE_INTERVAL, ML.MAVLINK_MSG_ID_HEARTBEAT, -1.0)
    assert ack.result == ML.MAV_RESULT_DENIED, "HEARTBEAT is never off"
    # A NaN message id is not HEARTBEAT (0).
    ack = gcs.command(ML.MAV_CMD_SET_MESSAGE_INTERVAL, float("nan"), 100.0)
    assert ack.result == ML.MAV_RESULT_DENIED, ack
    start = time.time()
    beats = 0
    while time.time() - start < 4.0:
        m = gcs.m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if m is not None and m.get_srcSystem() == 1:
            beats += 1
    rate = beats / 4.0
    print(f"heartbeat rate {rate:.2f} Hz after the refused intervals")
    assert 0.5 <= rate <= 1.5, rate
    assert not math.isnan(rate)
