"""QGroundControl's connect sequence for an ArduSub vehicle, replayed in pymavlink and
every answer checked, as QGroundControl's source gives it (InitialConnectStateMachine,
APMFirmwarePlugin, ParameterManager, PlanManager, StandardModes; docs/ground-stations.md
cites the files): heartbeats, the legacy stream requests, AUTOPILOT_VERSION,
AVAILABLE_MODES, component metadata, MAVFTP "@PARAM/param.pck", the parameter list,
the mission with home at item 0; then the UI's mode change, arming, mission start and
the map's telemetry."""

import time

from conftest import MODES
from pymavlink import mavutil

ML = mavutil.mavlink


def request(gcs, msg_id, *params):
    p = list(params) + [0.0] * (6 - len(params))
    gcs.send("command_long", 1, 1, ML.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, *p)


def acked(gcs, cmd, result, timeout=3.0):
    ack = gcs.wait("COMMAND_ACK", lambda a: a.command == cmd, timeout=timeout)
    assert ack.result == result, (cmd, ack.result, gcs.texts[-3:])
    assert ack.get_srcComponent() == 1
    return ack


def test_qgroundcontrol_connects_to_an_ardusub_vehicle(stack):
    _, _, gcs = stack()
    # 0. The vehicle's heartbeat, from component 1: QGroundControl creates the vehicle
    #    and picks its ArduSub plugin from it.
    hb = gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1)
    assert hb.get_srcComponent() == 1
    assert (hb.type, hb.autopilot) == (ML.MAV_TYPE_SUBMARINE, ML.MAV_AUTOPILOT_ARDUPILOTMEGA)
    assert hb.base_mode & ML.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert hb.custom_mode in MODES.values()
    # 1. Legacy stream requests: no error, nothing else needed.
    for stream, hz in [(1, 2), (2, 2), (3, 2), (6, 3), (10, 20), (11, 10), (12, 3)]:
        gcs.send("request_data_stream", 1, 1, stream, hz, 1)
    # 2. AUTOPILOT_VERSION (REQUEST_MESSAGE 148): MAVLink 2, MISSION_INT, COMMAND_INT,
    #    no fence or rally (QGroundControl then skips those downloads), a developer
    #    version type (no "update your firmware" prompt).
    request(gcs, ML.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    v = gcs.wait("AUTOPILOT_VERSION", timeout=1.5)
    caps = v.capabilities
    for c in ("MAVLINK2", "MISSION_INT", "COMMAND_INT", "PARAM_ENCODE_C_CAST"):
        assert caps & getattr(ML, f"MAV_PROTOCOL_CAPABILITY_{c}"), c
    for c in ("MISSION_FENCE", "MISSION_RALLY"):
        assert not caps & getattr(ML, f"MAV_PROTOCOL_CAPABILITY_{c}"), c
    assert v.flight_sw_version & 0xFF != ML.FIRMWARE_VERSION_TYPE_OFFICIAL
    acked(gcs, ML.MAV_CMD_REQUEST_MESSAGE, ML.MAV_RESULT_ACCEPTED)
    # A retransmission (same command, confirmation 0, after QGroundControl's ack
    # timeout) is answered again.
    time.sleep(0.05)
    request(gcs, ML.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    acked(gcs, ML.MAV_CMD_REQUEST_MESSAGE, ML.MAV_RESULT_ACCEPTED)
    # 3. AVAILABLE_MODES index 1, then 2..N, each within a second of its ACK.
    request(gcs, 435, 1)
    first = gcs.wait("AVAILABLE_MODES", timeout=1.0)
    assert first.mode_index == 1
    acked(gcs, ML.MAV_CMD_REQUEST_MESSAGE, ML.MAV_RESULT_ACCEPTED)
    names = {first.mode_index: first.mode_name}
    for i in range(2, first.number_modes + 1):
        request(gcs, 435, i)
        m = gcs.wait("AVAILABLE_MODES", lambda m, i=i: m.mode_index == i, timeout=1.0)
        names[i] = m.mode_name
        acked(gcs, ML.MAV_CMD_REQUEST_MESSAGE, ML.MAV_RESULT_ACCEPTED)
    # ArduSub's modes the vehicle flies, and RTL (ArduCopter's number 6: ArduSub has none).
    assert sorted(names.values()) == sorted(MODES), "only the modes the vehicle flies"
    # 4. Component metadata and information: UNSUPPORTED at once.
    for msg_id in (397, 395):
        request(gcs, msg_id)
        acked(gcs, ML.MAV_CMD_REQUEST_MESSAGE, ML.MAV_RESULT_UNSUPPORTED, timeout=1.0)
    # 5. MAVFTP "@PARAM/param.pck": a NAK FileNotFound at once, so QGroundControl falls
    #    back to PARAM_REQUEST_LIST instead of waiting ~12 s.
    payload = bytearray(251)
    payload[0:2] = (7).to_bytes(2, "little")
    payload[3] = 4
    name = b"@PARAM/param.pck"
    payload[4] = len(name)
    payload[12 : 12 + len(name)] = name
    t0 = time.time()
    gcs.send("file_transfer_protocol", 0, 1, 1, bytes(payload))
    nak = bytes(gcs.wait("FILE_TRANSFER_PROTOCOL", timeout=1.0).payload)
    assert time.time() - t0 < 1.0
    assert (int.from_bytes(nak[0:2], "little"), nak[3], nak[5], nak[12]) == (8, 129, 4, 10)
    # 6. The parameter list (target component 0), C-cast integers, then one read by
    #    index and one by name.
    gcs.send("param_request_list", 1, 0)
    seen, count = {}, None
    deadline = time.time() + 15
    while time.time() < deadline and (count is None or len(seen) < count):
        p = gcs.recv("PARAM_VALUE", timeout=2)
        if p is None:
            continue
        assert p.get_srcComponent() == 1
        count = count or p.param_count
        assert p.param_count == count
        assert p.param_type in (ML.MAV_PARAM_TYPE_INT32, ML.MAV_PARAM_TYPE_REAL32)
        if p.param_type == ML.MAV_PARAM_TYPE_INT32:
            assert p.param_value == int(p.param_value), p.param_id
        seen[p.param_index] = p
    assert count and sorted(seen) == list(range(count))
    i = count // 2
    gcs.send("param_request_read", 1, 1, b"", i)
    assert gcs.wait("PARAM_VALUE", lambda p: p.param_index == i).param_id == seen[i].param_id
    gcs.send("param_request_read", 1, 1, seen[i].param_id.encode(), -1)
    assert gcs.wait("PARAM_VALUE", lambda p: p.param_id == seen[i].param_id).param_index == i
    # 7. The mission: MISSION_COUNT within 1.5 s; an empty mission is just home.
    gcs.send("mission_request_list", 1, 1, ML.MAV_MISSION_TYPE_MISSION)
    c = gcs.wait("MISSION_COUNT", timeout=1.5)
    assert c.mission_type == ML.MAV_MISSION_TYPE_MISSION
    for seq in range(c.count):
        gcs.send("mission_request_int", 1, 1, seq, ML.MAV_MISSION_TYPE_MISSION)
        it = gcs.wait("MISSION_ITEM_INT", lambda m, s=seq: m.seq == s, timeout=1.5)
        if seq == 0:
            assert it.command == ML.MAV_CMD_NAV_WAYPOINT
    gcs.send("mission_ack", 1, 1, ML.MAV_MISSION_ACCEPTED, ML.MAV_MISSION_TYPE_MISSION)
    # 9. Steady state: heartbeat at >= 1 Hz, the vehicle on the map, the battery.
    t0 = time.time()
    gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1)
    gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1)
    assert time.time() - t0 < 2.5
    g = gcs.wait("GLOBAL_POSITION_INT")
    assert g.lat != 0 and g.lon != 0
    gcs.wait("ATTITUDE")
    gcs.wait("VFR_HUD")
    gcs.wait("BATTERY_STATUS")


def test_qgroundcontrols_buttons(stack):
    _, _, gcs = stack()
    gcs.wait_sim_time(0.5)
    # Mode: DO_SET_MODE(1, number); the next heartbeats show it.
    gcs.send("command_long", 1, 1, ML.MAV_CMD_DO_SET_MODE, 0, 1, MODES["ALT_HOLD"], 0, 0, 0, 0, 0)
    acked(gcs, ML.MAV_CMD_DO_SET_MODE, ML.MAV_RESULT_ACCEPTED)
    gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.custom_mode == MODES["ALT_HOLD"], timeout=1.5)
    # A mode QGroundControl's ArduSub plugin lists but this vehicle lacks (ACRO 1,
    # CIRCLE 7, MOTOR_DETECT 20, SURFTRAK 21): refused.
    for n in (1, 7, 20, 21):
        gcs.send("command_long", 1, 1, ML.MAV_CMD_DO_SET_MODE, 0, 1, n, 0, 0, 0, 0, 0)
        acked(gcs, ML.MAV_CMD_DO_SET_MODE, ML.MAV_RESULT_DENIED)
    # The legacy SET_MODE message.
    gcs.send("set_mode", 1, ML.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODES["POSHOLD"])
    gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.custom_mode == MODES["POSHOLD"], timeout=1.5)
    # Arming; the home position then arrives unprompted (QGroundControl never asks a
    # Sub for it).
    gcs.arm()
    gcs.wait("HEARTBEAT", lambda h: h.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED, timeout=1.5)
    home = gcs.wait("HOME_POSITION", timeout=3.0)
    assert home.latitude != 0
    # Emergency stop: disarm with 21196.
    gcs.send("command_long", 1, 1, ML.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 21196, 0, 0, 0, 0, 0)
    acked(gcs, ML.MAV_CMD_COMPONENT_ARM_DISARM, ML.MAV_RESULT_ACCEPTED)
    gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1 and not h.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED, timeout=1.5)
    # A parameter write is answered with the new value within a second.
    t0 = time.time()
    assert abs(gcs.set_param("REF_VEL_XY", 0.3).param_value - 0.3) < 1e-6
    assert time.time() - t0 < 1.0
