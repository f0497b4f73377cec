"""What ground stations ask of any MAVLink vehicle, over real sockets against plant-sim:
the identity, mode encodings, unknown commands, parameter errors and integers, the map and
status-bar messages (GLOBAL_POSITION_INT, HOME_POSITION, EXTENDED_SYS_STATE, SYSTEM_TIME,
BATTERY_STATUS), TIMESYNC and PROTOCOL_VERSION."""

import struct
import time

from conftest import MODES, write_scenario
from pymavlink import mavutil

ML = mavutil.mavlink


def request(gcs, msg_id, name):
    """MAV_CMD_REQUEST_MESSAGE; the message may come before or after the ACK."""
    gcs.send("command_long", 1, 1, ML.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, 0, 0, 0, 0, 0, 0)
    return gcs.wait(name)


def test_an_unknown_command_number_gets_unsupported_with_its_number(stack):
    _, _, gcs = stack()
    # 42999 is no MAV_CMD: rust-mavlink cannot decode the frame, the spec still asks
    # for an acknowledgement echoing the number.
    ack = gcs.command(42999, 1.0)
    assert ack.result == ML.MAV_RESULT_UNSUPPORTED
    assert ack.target_system == 255 and ack.target_component == 190
    # Through COMMAND_INT too.
    gcs.send("command_int", 1, 1, ML.MAV_FRAME_GLOBAL, 42998, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert gcs.wait("COMMAND_ACK", lambda a: a.command == 42998).result == ML.MAV_RESULT_UNSUPPORTED
    # A known command with a frame number MAVLink does not define: refused with why.
    gcs.send("command_int", 1, 1, 250, ML.MAV_CMD_DO_SET_HOME, 0, 0, 1, 0, 0, 0, 0, 0, 0)
    gcs.wait("STATUSTEXT", lambda t: "COMMAND_INT" in t.text and "undefined enum" in t.text)


def test_a_mode_command_in_px4s_encoding_is_refused_and_changes_nothing(stack):
    _, _, gcs = stack()
    gcs.wait_sim_time(0.5)
    assert gcs.set_mode("POSHOLD").result == ML.MAV_RESULT_ACCEPTED
    # MAVSDK's start_mission on a PX4-like vehicle: DO_SET_MODE(129, 4, 4) = AUTO.MISSION;
    # 4 alone is GUIDED here.
    ack = gcs.command(ML.MAV_CMD_DO_SET_MODE, 129, 4, 4)
    assert ack.result == ML.MAV_RESULT_DENIED
    gcs.wait("STATUSTEXT", lambda t: "param3 = 4 is not 0: ArduSub" in t.text)
    # SET_MODE with PX4's custom_mode layout (main 4 in bits 16-23, sub 4 in 24-31).
    gcs.send("set_mode", 1, ML.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, (4 << 16) | (4 << 24))
    gcs.wait("STATUSTEXT", lambda t: "unknown mode 67371008 (PX4" in t.text)
    hb = gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1)
    assert hb.custom_mode == MODES["POSHOLD"]
    assert hb.autopilot == ML.MAV_AUTOPILOT_ARDUPILOTMEGA


def test_parameter_errors_and_integers(stack):
    _, _, gcs = stack()
    # C-cast encoding (ArduPilot's; AUTOPILOT_VERSION says PARAM_ENCODE_C_CAST): an
    # INT32 parameter's value is its float value.
    gcs.send("param_request_read", 1, 1, b"FS_GCS_ACTION", -1)
    p = gcs.wait("PARAM_VALUE", lambda p: p.param_id == "FS_GCS_ACTION")
    assert p.param_type == ML.MAV_PARAM_TYPE_INT32 and p.param_value == int(p.param_value)
    v = request(gcs, ML.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION")
    assert v.capabilities & ML.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert not v.capabilities & ML.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    other = 3.0 if p.param_value != 3.0 else 2.0
    back = gcs.set_param("FS_GCS_ACTION", other, ML.MAV_PARAM_TYPE_INT32)
    assert back.param_value == other and back.param_type == ML.MAV_PARAM_TYPE_INT32
    # A client that assumed the bytewise encoding sends 1 as 1.4e-45: refused, saying so.
    one_bytewise = struct.unpack("<f", struct.pack("<i", 1))[0]
    gcs.send("param_set", 1, 1, b"FS_GCS_ACTION", one_bytewise, ML.MAV_PARAM_TYPE_INT32)
    err = gcs.wait("PARAM_ERROR", lambda e: e.param_id == "FS_GCS_ACTION")
    assert err.error == ML.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    assert gcs.wait("PARAM_VALUE", lambda p: p.param_id == "FS_GCS_ACTION").param_value == other
    gcs.wait("STATUSTEXT", lambda t: "bytewise" in t.text and "C_CAST" in t.text)
    # Out of range: PARAM_ERROR, the unchanged value, the reason.
    gcs.send("param_set", 1, 1, b"FADSC_K2_X", -3.0, ML.MAV_PARAM_TYPE_REAL32)
    err = gcs.wait("PARAM_ERROR", lambda e: e.param_id == "FADSC_K2_X")
    assert err.error == ML.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    assert err.target_system == 255
    # Unknown id, on set and on read.
    gcs.send("param_set", 1, 1, b"NO_SUCH_PARAM", 1.0, ML.MAV_PARAM_TYPE_REAL32)
    assert gcs.wait("PARAM_ERROR", lambda e: e.param_id == "NO_SUCH_PARAM").error == ML.MAV_PARAM_ERROR_DOES_NOT_EXIST
    gcs.send("param_request_read", 1, 1, b"NO_SUCH_READ", -1)
    assert gcs.wait("PARAM_ERROR", lambda e: e.param_id == "NO_SUCH_READ").error == ML.MAV_PARAM_ERROR_DOES_NOT_EXIST


def test_map_and_status_bar_messages(stack):
    _, _, gcs = stack()
    gcs.wait_sim_time(0.5)
    # The origin is the configuration's: GLOBAL_POSITION_INT is streamed about it.
    origin = request(gcs, ML.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, "GPS_GLOBAL_ORIGIN")
    g = gcs.wait("GLOBAL_POSITION_INT")
    lp = gcs.wait("LOCAL_POSITION_NED")
    assert abs(g.lat - origin.latitude) < 200 and abs(g.lon - origin.longitude) < 200, "within 2 m"
    assert abs(g.alt / 1000.0 + lp.z) < 0.1, "altitude is minus depth"
    # No home before arming; it is set at arming, where the vehicle is.
    ack = gcs.command(ML.MAV_CMD_REQUEST_MESSAGE, ML.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack.result == ML.MAV_RESULT_FAILED
    gcs.wait("STATUSTEXT", lambda t: "no home yet" in t.text)
    # Asked again (MAVSDK polls every 2 s): FAILED, the reason not repeated.
    assert gcs.command(ML.MAV_CMD_REQUEST_MESSAGE, ML.MAVLINK_MSG_ID_HOME_POSITION).result == ML.MAV_RESULT_FAILED
    ext = gcs.wait("EXTENDED_SYS_STATE")
    assert ext.landed_state == ML.MAV_LANDED_STATE_ON_GROUND
    gcs.arm()
    home = gcs.wait("HOME_POSITION")
    assert abs(home.latitude - origin.latitude) < 200 and abs(home.longitude - origin.longitude) < 200
    assert gcs.wait("EXTENDED_SYS_STATE", lambda e: e.landed_state == ML.MAV_LANDED_STATE_IN_AIR)
    # DO_SET_HOME to a place 10 m north (COMMAND_INT: exact in 1e-7 deg).
    north = origin.latitude + int(round(10.0 / 6378137.0 * 57.29577951308232 * 1e7))
    gcs.send("command_int", 1, 1, ML.MAV_FRAME_GLOBAL, ML.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 0, 0, north, origin.longitude, -2.0)
    assert gcs.wait("COMMAND_ACK", lambda a: a.command == ML.MAV_CMD_DO_SET_HOME).result == ML.MAV_RESULT_ACCEPTED
    home = gcs.wait("HOME_POSITION", lambda h: h.latitude == north)
    assert abs(home.x - 10.0) < 0.01 and abs(home.z - 2.0) < 0.01 and home.altitude == -2000
    # A mission download's item 0 is that home (ArduPilot's convention).
    gcs.send("mission_request_list", 1, 1, ML.MAV_MISSION_TYPE_MISSION)
    gcs.wait("MISSION_COUNT")
    gcs.send("mission_request_int", 1, 1, 0, ML.MAV_MISSION_TYPE_MISSION)
    item0 = gcs.wait("MISSION_ITEM_INT", lambda m: m.seq == 0)
    assert (item0.x, item0.y, item0.z) == (north, origin.longitude, -2.0)
    gcs.send("mission_ack", 1, 1, ML.MAV_MISSION_ACCEPTED, ML.MAV_MISSION_TYPE_MISSION)
    # A place that is not one.
    ack = gcs.command(ML.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 95.0, 0.0, 0.0)
    assert ack.result == ML.MAV_RESULT_DENIED
    # SYSTEM_TIME: Unix time and time since start.
    st = gcs.wait("SYSTEM_TIME")
    assert abs(st.time_unix_usec / 1e6 - time.time()) < 5.0
    # BATTERY_STATUS relayed from plant-sim's battery model, once it reports one.
    bat = gcs.wait("BATTERY_STATUS", timeout=10)
    assert 12.0 < bat.voltages[0] / 1000.0 < 17.5 and 0 <= bat.battery_remaining <= 100
    assert bat.fault_bitmask == 0


def test_timesync_and_protocol_version(stack):
    _, _, gcs = stack()
    ts1 = 123456789
    gcs.send("timesync", 0, ts1)
    gcs.wait("TIMESYNC", lambda t: t.ts1 == ts1 and t.tc1 != 0)
    gcs.send("command_long", 1, 1, ML.MAV_CMD_REQUEST_PROTOCOL_VERSION, 0, 1, 0, 0, 0, 0, 0, 0)
    # pymavlink 2.4.50 no longer knows PROTOCOL_VERSION (deprecated in 2025): read the
    # payload of message 300 (MAVLink 2 trims its trailing zeros).
    deadline = time.time() + 10
    while time.time() < deadline:
        m = gcs.m.recv_match(blocking=True, timeout=1)
        if m is not None and m.get_type() == "UNKNOWN_300":
            payload = bytes(m.get_msgbuf()[10:-2]) + bytes(22)
            version, lo, hi = struct.unpack("<HHH", payload[:6])
            assert version == 200 and lo <= 200 <= hi
            break
    else:
        raise AssertionError("no PROTOCOL_VERSION")
    assert gcs.wait("COMMAND_ACK", lambda a: a.command == ML.MAV_CMD_REQUEST_PROTOCOL_VERSION).result == ML.MAV_RESULT_ACCEPTED


def collect(gcs, name, timeout=3.0):
    """Every `name` message until 1 s passes without one (or `timeout` without any)."""
    out = []
    deadline = time.time() + timeout
    while time.time() < deadline:
        m = gcs.m.recv_match(type=name, blocking=True, timeout=0.5)
        if m is not None:
            out.append(m)
            deadline = time.time() + 1.0
    return out


def test_standard_modes_as_qgroundcontrol_asks_for_them(stack):
    _, _, gcs = stack()
    # QGroundControl asks for index 1, then 2..N; 0 asks for all.
    gcs.send("command_long", 1, 1, ML.MAV_CMD_REQUEST_MESSAGE, 0, 435, 0, 0, 0, 0, 0, 0)
    modes = {m.mode_index: m for m in collect(gcs, "AVAILABLE_MODES")}
    assert sorted(modes) == list(range(1, 9)) and {m.number_modes for m in modes.values()} == {8}
    by_name = {m.mode_name: m for m in modes.values()}
    # ArduSub's numbers, and RTL at ArduCopter's 6 (ArduSub has no RTL).
    assert {n: m.custom_mode for n, m in by_name.items()} == MODES
    assert [m.custom_mode for _, m in sorted(modes.items())] == sorted(MODES.values()), "by number"
    assert by_name["AUTO"].standard_mode == ML.MAV_STANDARD_MODE_MISSION
    assert by_name["RTL"].standard_mode == ML.MAV_STANDARD_MODE_SAFE_RECOVERY
    assert by_name["POSHOLD"].standard_mode == ML.MAV_STANDARD_MODE_NON_STANDARD
    gcs.send("command_long", 1, 1, ML.MAV_CMD_REQUEST_MESSAGE, 0, 435, 2, 0, 0, 0, 0, 0)
    one = collect(gcs, "AVAILABLE_MODES")
    assert [m.mode_index for m in one] == [2]
    assert gcs.command(ML.MAV_CMD_REQUEST_MESSAGE, 435, 9).result == ML.MAV_RESULT_DENIED
    # CURRENT_MODE goes out with each HEARTBEAT.
    assert gcs.wait("CURRENT_MODE").custom_mode == MODES["MANUAL"]
    # DO_SET_STANDARD_MODE: MISSION is AUTO (refused without a mission, with the reason);
    # a standard mode the vehicle lacks is FAILED, as the spec asks.
    gcs.wait_sim_time(0.5)
    ack = gcs.command(ML.MAV_CMD_DO_SET_STANDARD_MODE, ML.MAV_STANDARD_MODE_MISSION)
    assert ack.result == ML.MAV_RESULT_DENIED
    gcs.wait("STATUSTEXT", lambda t: "AUTO needs a mission" in t.text)
    ack = gcs.command(ML.MAV_CMD_DO_SET_STANDARD_MODE, ML.MAV_STANDARD_MODE_ORBIT)
    assert ack.result == ML.MAV_RESULT_FAILED


def test_mavftp_is_refused_at_once_and_the_prearm_bit_reports_readiness(stack):
    _, _, gcs = stack()
    # QGroundControl and MAVProxy try "@PARAM/param.pck" over MAVFTP first; without an
    # answer QGroundControl waits ~12 s before PARAM_REQUEST_LIST.
    payload = bytearray(251)
    payload[0:2] = (41).to_bytes(2, "little")
    payload[3] = 4  # OpenFileRO
    name = b"@PARAM/param.pck"
    payload[4] = len(name)
    payload[12 : 12 + len(name)] = name
    gcs.send("file_transfer_protocol", 0, 1, 1, bytes(payload))
    nak = gcs.wait("FILE_TRANSFER_PROTOCOL", timeout=3)
    p = bytes(nak.payload)
    assert int.from_bytes(p[0:2], "little") == 42 and p[3] == 129 and p[5] == 4 and p[12] == 10
    assert nak.target_system == 255 and nak.target_component == 190
    # SYS_STATUS: the pre-arm check bit is present, and healthy once arming would pass.
    bit = ML.MAV_SYS_STATUS_PREARM_CHECK
    s = gcs.wait("SYS_STATUS")
    assert s.onboard_control_sensors_present & bit
    s = gcs.wait("SYS_STATUS", lambda s: s.onboard_control_sensors_health & bit, timeout=20)
    assert 12.0 < s.voltage_battery / 1000.0 < 17.5, "the plant's battery"
    gcs.arm()


def test_ardupilots_force_arm_magic(stack):
    _, _, gcs = stack()
    # QGroundControl force-arms an ArduPilot vehicle with param2 = 2989; at once after
    # start the estimate has not converged, so only a forced arming passes.
    ack = gcs.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 1, 2989)
    assert ack.result == ML.MAV_RESULT_ACCEPTED
    assert gcs.wait("HEARTBEAT", lambda h: h.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED)


def test_battery_failsafe_surfaces_and_refuses_to_arm_again(stack, tmp_path):
    # plant-sim's pack at 5 % charge: about 3.1 V a cell, below BATT_CRT_VOLT (3.3 V).
    scenario = write_scenario(tmp_path, "flat", replace=[("[noise]", "[battery]\ninitial_soc = 0.05\n\n[noise]")])
    _, _, gcs = stack(scenario=scenario)
    assert gcs.set_param("BATT_LOW_TIMER", 1.0).param_value == 1.0
    # A critical threshold above the low one is refused with the reason.
    gcs.send("param_set", 1, 1, b"BATT_CRT_VOLT", 15.0, ML.MAV_PARAM_TYPE_REAL32)
    gcs.wait("STATUSTEXT", lambda t: "BATT_CRT_VOLT is above BATT_LOW_VOLT" in t.text)
    gcs.arm()
    assert gcs.set_mode("POSHOLD").result == ML.MAV_RESULT_ACCEPTED
    t = gcs.wait("STATUSTEXT", lambda t: t.text.startswith("Battery Critical"), timeout=20)
    assert "surfacing" in t.text and " V" in t.text
    hb = gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.custom_mode == MODES["SURFACE"])
    assert hb.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED
    # CURRENT_MODE: the failsafe's SURFACE, the pilot's POSHOLD as the intended mode.
    cur = gcs.wait("CURRENT_MODE", lambda c: c.custom_mode == MODES["SURFACE"])
    assert cur.intended_custom_mode == MODES["POSHOLD"]
    # SYS_STATUS: the battery present and unhealthy.
    bit = ML.MAV_SYS_STATUS_SENSOR_BATTERY
    s = gcs.wait("SYS_STATUS")
    assert s.onboard_control_sensors_present & bit and not s.onboard_control_sensors_health & bit
    # Disarmed, it does not arm again until the pack is replaced (a restart).
    assert gcs.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == ML.MAV_RESULT_ACCEPTED
    ack = gcs.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == ML.MAV_RESULT_DENIED
    gcs.wait("STATUSTEXT", lambda t: "battery critical" in t.text)
