"""MAVSDK-Python 4.1 (the native binding: ctypes over libcmavsdk, not gRPC) as a ground
station on its own TCP link, against plant-sim and the daemon, with the conftest
pymavlink Gcs on the usual udpin link beside it. MAVSDK's traffic goes through a small
relay in this file that decodes what MAVSDK sends, so that the tests can say what went
out on the wire and what never left MAVSDK.

What works: an ArduPilot submarine found; telemetry (flight mode, armed, position,
battery, home, landed state); parameters (C-cast, PARAM_ERROR answered at once);
MissionRaw upload, download, set-current and progress with ArduPilot's home at seq 0.

What does not on this link, asserted so that the tests document it (docs/notes-mavsdk.md
has the MAVSDK sources; a link in PX4's convention, test_mavsdk_px4.py, is the way round
it): every MAVSDK mode change (MissionRaw.start_mission / pause_mission,
Action.return_to_launch / hold) fails inside MAVSDK with UNKNOWN and nothing on the wire,
because SystemImpl::make_command_ardupilot_mode has no mode table for
MAV_TYPE_SUBMARINE; the mission is started with MAV_CMD_MISSION_START through MAVSDK's
MavlinkDirect plugin instead, and the dive ended with Action.land (MAV_CMD_NAV_LAND,
which the daemon answers with SURFACE). The high-level Mission plugin ignores ArduPilot's
home, so its first waypoint is taken for the home. Action.arm_force sends a forced
*disarm*, and Action.arm while the vehicle is in SURFACE (MAVSDK's "Land") arms the
vehicle and then crashes the MAVSDK process: MAVSDK bugs, recorded here as they are.

The synchronous API is used (the package's asyncio API wraps it in executor threads);
subscriptions feed queues, and every wait has a deadline."""

import math
import queue
import signal
import subprocess
import sys
import time

import pytest
from conftest import MODES, write_scenario
from mavsdk import Autopilot, Vehicle
from mavsdk.plugins.action import ActionError, ActionResult
from mavsdk.plugins.mission import Mission, MissionError, MissionPlan, MissionResult
from mavsdk.plugins.mission import MissionItem as PlanItem
from mavsdk.plugins.mission_raw import MissionRawError, MissionRawResult
from mavsdk.plugins.param import ParamError, ParamResult
from mavsdk.plugins.telemetry import FlightMode, LandedState
from mavsdk_client import (EARTH_RADIUS, ML, arm, direct_command, fields, item, mode_is, north_east,
                           progress_until, start, until)
from missions import ORIGIN, upload

NO_SUB_MODES = "Cannot translate flight mode to ArduPilot mode, for MAV_TYPE: 12"
MODE_COMMANDS = (ML.MAV_CMD_DO_SET_MODE, ML.MAV_CMD_DO_SET_STANDARD_MODE)


@pytest.fixture
def mavsdk_stack(stack):
    """`stack` plus a `tcpin:` link for MAVSDK in ArduSub's convention: (plant, autopilot,
    Gcs, Sdk, port)."""
    sdks = []
    yield lambda scenario=None: start(stack, sdks, scenario=scenario)
    for sdk in sdks:
        sdk.destroy()


def test_identity_and_telemetry(mavsdk_stack, tmp_path):
    # The pack at 55 % charge: 4 cells at OCV(0.55) = 3.76 V, 15.04 V, less 1 A (hotel
    # load) x 0.03 ohm while disarmed: 15.01 V (plant-sim's model, docs/plant-sim.md).
    scenario = write_scenario(tmp_path, "soc55", replace=[("[noise]", "[battery]\ninitial_soc = 0.55\n\n[noise]")])
    _, _, gcs, sdk, _ = mavsdk_stack(scenario)
    system, tel = sdk.system, sdk.telemetry
    assert system.autopilot_type() == Autopilot.ARDUPILOT
    assert system.vehicle_type() == Vehicle.SUBMARINE
    # Faster streams, so that each change shows within a fraction of a second: HEARTBEAT
    # from pymavlink (MAVSDK has no rate call for it), the rest through MAVSDK's own
    # set_rate_* (SET_MESSAGE_INTERVAL; each raises TelemetryError unless ACCEPTED).
    assert gcs.interval(ML.MAVLINK_MSG_ID_HEARTBEAT, 10).result == ML.MAV_RESULT_ACCEPTED
    tel.set_rate_landed_state(10.0)
    tel.set_rate_home(10.0)
    tel.set_rate_battery(5.0)
    assert {c.param1 for c in sdk.tap.commands(ML.MAV_CMD_SET_MESSAGE_INTERVAL)} >= {
        ML.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, ML.MAVLINK_MSG_ID_HOME_POSITION, ML.MAVLINK_MSG_ID_BATTERY_STATUS}

    # Flight modes set by pymavlink, as MAVSDK names them: ArduSub's numbers read through
    # MAVSDK's Copter table (to_flight_mode_from_ardupilot_copter_mode); MANUAL (19) is
    # not in it.
    until(mode_is(sdk, FlightMode.UNKNOWN), "MANUAL as UNKNOWN")
    gcs.wait_sim_time(0.5)  # the modes below need a position estimate
    wp = dict(frame=3, command=16, current=0, autocontinue=1, params=[0.0] * 4,
              x=round(ORIGIN[0] * 1e7), y=round(ORIGIN[1] * 1e7), z=-0.5)
    assert upload(gcs, [wp]).type == ML.MAV_MISSION_ACCEPTED  # AUTO needs a mission
    for name, mode in [("STABILIZE", FlightMode.STABILIZED), ("ALT_HOLD", FlightMode.ALTCTL),
                       ("POSHOLD", FlightMode.POSCTL), ("AUTO", FlightMode.MISSION),
                       ("GUIDED", FlightMode.OFFBOARD), ("SURFACE", FlightMode.LAND),
                       ("MANUAL", FlightMode.UNKNOWN)]:
        assert gcs.set_mode(name).result == ML.MAV_RESULT_ACCEPTED, name
        until(mode_is(sdk, mode), f"{name} as {mode.name}", timeout=5)

    # Disarmed: landed, no home yet, at the origin (GLOBAL_POSITION_INT about it).
    assert not tel.armed()
    until(lambda: tel.landed_state() == LandedState.ON_GROUND, "ON_GROUND")
    assert not tel.in_air()
    pos = until(lambda: (p := tel.position()) and not math.isnan(p.latitude_deg) and p, "a position")
    assert abs(pos.latitude_deg - ORIGIN[0]) < 2e-5 and abs(pos.longitude_deg - ORIGIN[1]) < 3e-5, "within 2 m"
    assert math.isnan(tel.home().latitude_deg), "no HOME_POSITION before arming"

    # Battery: BATTERY_STATUS (voltages[0] the pack, the others UINT16_MAX, which MAVSDK's
    # sum stops at), battery_remaining the state of charge, truncated.
    bat = until(lambda: (b := tel.battery()) and b.voltage_v > 1.0 and b, "BATTERY_STATUS")
    assert abs(bat.voltage_v - 15.01) < 0.01, bat
    assert bat.remaining_percent == 54.0, bat
    assert bat.id == 0 and math.isnan(bat.temperature_degc), bat

    # Armed by MAVSDK: home is set where the vehicle is; it is "in air" (in the water).
    arm(sdk)
    until(tel.armed, "armed")
    until(lambda: tel.landed_state() == LandedState.IN_AIR, "IN_AIR")
    assert tel.in_air()
    home = until(lambda: (h := tel.home()) and not math.isnan(h.latitude_deg) and h, "HOME_POSITION")
    assert abs(home.latitude_deg - ORIGIN[0]) < 2e-5 and abs(home.longitude_deg - ORIGIN[1]) < 3e-5, home

    # Down to 1 m in ALT_HOLD (pymavlink's setpoint): the altitude is minus the depth; the
    # relative altitude is above home (GLOBAL_POSITION_INT.relative_alt), which is where
    # the vehicle was at arming: a little under the surface, as it sinks while disarmed.
    assert gcs.set_mode("ALT_HOLD").result == ML.MAV_RESULT_ACCEPTED
    gcs.send("set_position_target_local_ned", 0, 1, 1, ML.MAV_FRAME_LOCAL_NED, 0b0000101111111011,
             0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0, 0)
    until(mode_is(sdk, FlightMode.ALTCTL), "ALT_HOLD")

    def settled():
        ned = tel.position_velocity_ned().position
        p = tel.position()
        return abs(ned.down_m - 1.0) < 0.02 and abs(p.absolute_altitude_m + ned.down_m) < 0.02 and (p, ned)

    p, ned = until(settled, "1 m deep, altitude -1 m", timeout=20)
    assert p.relative_altitude_m == pytest.approx(p.absolute_altitude_m - home.absolute_altitude_m, abs=0.02), (p, home)
    assert home.relative_altitude_m == 0.0 and home.absolute_altitude_m <= 0.0, home
    north = math.radians(p.latitude_deg - ORIGIN[0]) * EARTH_RADIUS
    east = math.radians(p.longitude_deg - ORIGIN[1]) * EARTH_RADIUS * math.cos(math.radians(ORIGIN[0]))
    assert abs(north - ned.north_m) < 0.2 and abs(east - ned.east_m) < 0.2, (north, east, ned)
    print(f"MAVSDK: battery {bat.voltage_v:.3f} V {bat.remaining_percent:.0f} %, home "
          f"{home.latitude_deg:.7f} {home.longitude_deg:.7f} {home.absolute_altitude_m:.3f} m, at 1 m: altitude "
          f"{p.absolute_altitude_m:.3f} m, relative {p.relative_altitude_m:.3f} m")


def test_parameters(mavsdk_stack):
    _, _, gcs, sdk, _ = mavsdk_stack()
    param = sdk.param
    # INT32, C-cast (MAVSDK decodes an ArduPilot's PARAM_VALUE with a cast).
    action = param.get_param_int("FS_GCS_ACTION")
    assert action in (1, 2, 3)
    other = 3 if action != 3 else 2
    param.set_param_int("FS_GCS_ACTION", other)
    assert param.get_param_int("FS_GCS_ACTION") == other
    # Read back by pymavlink too: the daemon holds it, as an INT32 carried as its float value.
    gcs.send("param_request_read", 1, 1, b"FS_GCS_ACTION", -1)
    p = gcs.wait("PARAM_VALUE", lambda p: p.param_id == "FS_GCS_ACTION")
    assert p.param_value == float(other) and p.param_type == ML.MAV_PARAM_TYPE_INT32
    # MAVSDK sent the value C-cast too (PARAM_SET 3.0, not the bytewise 4.2e-45).
    sets = [m for m in sdk.tap.of_type("PARAM_SET") if m.param_id == "FS_GCS_ACTION"]
    assert sets and {(m.param_value, m.param_type) for m in sets} == {(float(other), ML.MAV_PARAM_TYPE_INT32)}
    # REAL32.
    assert param.get_param_float("REF_VEL_XY") == pytest.approx(0.5)
    param.set_param_float("REF_VEL_XY", 0.3)
    assert param.get_param_float("REF_VEL_XY") == pytest.approx(0.3, abs=1e-7)
    # The wrong getter: MAVSDK checks the type PARAM_VALUE carries.
    with pytest.raises(ParamError) as e:
        param.get_param_float("FS_GCS_ACTION")
    assert e.value.result == ParamResult.WRONG_TYPE
    # Out of range: PARAM_ERROR comes back before the unchanged PARAM_VALUE, so MAVSDK
    # reports VALUE_OUT_OF_RANGE at once (not a retry, not a TIMEOUT after its retries).
    for name, value, setter in [("FS_GCS_ACTION", 7, param.set_param_int), ("FADSC_K2_X", -3.0, param.set_param_float)]:
        t0 = time.monotonic()
        with pytest.raises(ParamError) as e:
            setter(name, value)
        elapsed = time.monotonic() - t0
        assert e.value.result == ParamResult.VALUE_OUT_OF_RANGE, (name, e.value)
        assert elapsed < 2.0, (name, elapsed)
        assert len([m for m in sdk.tap.of_type("PARAM_SET") if m.param_id == name and m.param_value == value]) == 1
        print(f"MAVSDK set {name} = {value}: {e.value.result.name} in {elapsed * 1000:.0f} ms")
    assert param.get_param_int("FS_GCS_ACTION") == other, "unchanged"
    assert param.get_param_float("FADSC_K2_X") == pytest.approx(20.0)
    # Unknown names: DOES_NOT_EXIST from PARAM_ERROR, on read and on set.
    with pytest.raises(ParamError) as e:
        param.get_param_float("NO_SUCH_PARAM")
    assert e.value.result == ParamResult.DOES_NOT_EXIST
    with pytest.raises(ParamError) as e:
        param.set_param_float("NO_SUCH_PARAM", 1.0)
    assert e.value.result == ParamResult.DOES_NOT_EXIST
    # The whole list (PARAM_REQUEST_LIST), as many as each PARAM_VALUE's param_count says.
    everything = param.get_all_params()
    ints = {q.name: q.value for q in everything.int_params}
    floats = {q.name: q.value for q in everything.float_params}
    assert len(ints) + len(floats) == p.param_count, (len(ints), len(floats), p.param_count)
    assert ints["FS_GCS_ACTION"] == other and floats["REF_VEL_XY"] == pytest.approx(0.3, abs=1e-7)
    assert "CTRL_SCHEME" in ints and "FADSC_K1_X" in floats


def no_mode_change_sent(sdk):
    """MAVSDK sent no mode change of any kind (DO_SET_MODE, DO_SET_STANDARD_MODE, SET_MODE)."""
    return not [c for c in sdk.tap.commands() if c.command in MODE_COMMANDS] and not sdk.tap.of_type("SET_MODE")


def test_mission_raw_upload_download_fly_and_surface(mavsdk_stack):
    _, _, gcs, sdk, _ = mavsdk_stack()
    tel, mission, action = sdk.telemetry, sdk.mission, sdk.action
    assert gcs.interval(ML.MAVLINK_MSG_ID_HEARTBEAT, 10).result == ML.MAV_RESULT_ACCEPTED
    # No mission: ArduPilot's download is the home alone (the origin until arming).
    home = item(0, ML.MAV_FRAME_GLOBAL, ML.MAV_CMD_NAV_WAYPOINT, round(ORIGIN[0] * 1e7), round(ORIGIN[1] * 1e7), 0.0)
    assert [fields(b) for b in mission.download_mission()] == [fields(home)]
    # ArduPilot's numbering, as MAVSDK's own plan import builds it for ArduPilot
    # (MissionImport::parse_json): seq 0 the home (current 0), the mission from 1, the
    # first item current (the upload refuses anything but exactly one current). The home
    # here is the one the daemon downloads before arming, so the comparison is exact.
    rel = ML.MAV_FRAME_GLOBAL_RELATIVE_ALT
    items = [
        home,
        item(1, rel, ML.MAV_CMD_NAV_WAYPOINT, *north_east(1.5, 0.0), -1.0, current=1),
        item(2, rel, ML.MAV_CMD_NAV_WAYPOINT, *north_east(1.5, 1.5), -1.0),
    ]
    mission.upload_mission(items)
    back = mission.download_mission()
    assert [fields(b) for b in back] == [fields(i) for i in items]
    # MISSION_SET_CURRENT and MISSION_CURRENT, home-inclusive like MAVSDK's progress.
    assert mission.set_current_mission_item(2) == MissionRawResult.SUCCESS
    until(lambda: mission.mission_progress().current == 2, "current 2")
    assert mission.set_current_mission_item(1) == MissionRawResult.SUCCESS
    until(lambda: mission.mission_progress().current == 1, "current 1")

    progress = queue.Queue()
    mission.subscribe_mission_progress(lambda p, _: progress.put((p.current, p.total)))
    arm(sdk)
    until(tel.armed, "armed")

    # 1. MissionRaw.start_mission (and pause_mission): the DO_SET_MODE cannot be built for
    #    a submarine; MAVSDK answers UNKNOWN at once, logs why, and sends nothing.
    with pytest.raises(MissionRawError) as e:
        mission.start_mission()
    assert e.value.result == MissionRawResult.UNKNOWN
    assert sdk.logged(NO_SUB_MODES)
    with pytest.raises(MissionRawError) as e:
        mission.pause_mission()
    assert e.value.result == MissionRawResult.UNKNOWN
    assert no_mode_change_sent(sdk)
    assert gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1).custom_mode == MODES["MANUAL"]

    # 2. The ArduPilot way MAVSDK can still send: MAV_CMD_MISSION_START (param1 1, the
    #    first item) through MavlinkDirect; MissionRaw.mission_progress to the end.
    ack = direct_command(sdk, ML.MAV_CMD_MISSION_START, 1)
    assert ack["command"] == ML.MAV_CMD_MISSION_START and ack["result"] == ML.MAV_RESULT_ACCEPTED, ack
    until(mode_is(sdk, FlightMode.MISSION), "AUTO as MISSION")
    seen = progress_until(progress, (3, 3), timeout=30)
    # current: 1 while the first waypoint is flown (MISSION_CURRENT), 2 once it is
    # reached, 3 (= total) once the last is (MISSION_ITEM_REACHED seq + 1).
    currents = [c for c, _ in seen]
    assert currents == sorted(currents) and currents[-2:] == [2, 3] and {t for _, t in seen} == {3}, seen
    until(mission.is_mission_finished, "is_mission_finished (MISSION_STATE_COMPLETE)")
    until(mode_is(sdk, FlightMode.POSCTL), "POSHOLD at the end")
    ned = tel.position_velocity_ned().position
    assert math.dist((ned.north_m, ned.east_m, ned.down_m), (1.5, 1.5, 1.0)) < 0.3, ned

    # 3. Action.return_to_launch and Action.hold: mode changes too, failed the same way.
    for call in (action.return_to_launch, action.hold):
        with pytest.raises(ActionError) as e:
            call()
        assert e.value.result == ActionResult.UNKNOWN, call
    assert len(sdk.logged(NO_SUB_MODES)) == 4
    assert no_mode_change_sent(sdk)
    assert tel.flight_mode() == FlightMode.POSCTL

    # 4. Action.land sends MAV_CMD_NAV_LAND (param4 NaN: keep the heading), no mode
    #    change: the daemon surfaces (SURFACE, MAVSDK's LAND).
    action.land()
    lands = sdk.tap.commands(ML.MAV_CMD_NAV_LAND)
    assert lands and all(c.get_type() == "COMMAND_LONG" and math.isnan(c.param4) for c in lands), lands
    until(mode_is(sdk, FlightMode.LAND), "SURFACE as LAND")
    until(lambda: tel.position().absolute_altitude_m > -0.05, "at the surface", timeout=20)
    action.disarm()
    until(lambda: not tel.armed(), "disarmed")
    assert no_mode_change_sent(sdk)
    sent = [(c.command, c.param1) for c in sdk.tap.commands() if c.command in (
        ML.MAV_CMD_COMPONENT_ARM_DISARM, ML.MAV_CMD_MISSION_START, ML.MAV_CMD_NAV_LAND)]
    order = [c for i, c in enumerate(sent) if i == 0 or c != sent[i - 1]]  # retransmissions as one
    assert order == [(ML.MAV_CMD_COMPONENT_ARM_DISARM, 1.0), (ML.MAV_CMD_MISSION_START, 1.0),
                     (ML.MAV_CMD_NAV_LAND, 0.0), (ML.MAV_CMD_COMPONENT_ARM_DISARM, 0.0)], sent
    print(f"MAVSDK mission progress {seen}")


def test_mavsdk_mission_plugin_takes_the_first_waypoint_for_home(mavsdk_stack):
    """The high-level Mission plugin knows nothing of ArduPilot's home (MissionImpl, unlike
    MissionRaw's plan import): it uploads the first waypoint as seq 0, which an ArduPilot
    vehicle (the daemon too) takes as the home and does not store; and it cannot download
    an ArduPilot mission back, the home being in MAV_FRAME_GLOBAL."""
    _, _, gcs, sdk, _ = mavsdk_stack()
    wps = [north_east(2.0, 0.0), north_east(2.0, 2.0)]
    plan = MissionPlan([PlanItem(latitude_deg=lat * 1e-7, longitude_deg=lon * 1e-7, relative_altitude_m=-1.0,
                                 speed_m_s=math.nan, is_fly_through=False) for lat, lon in wps])
    mission = Mission(sdk.system)
    assert mission.upload_mission(plan) == MissionResult.SUCCESS
    sent = {m.seq: (m.x, m.y) for m in sdk.tap.of_type("MISSION_ITEM_INT")}
    assert sent == {0: wps[0], 1: wps[1]}, sent
    gcs.wait("STATUSTEXT", lambda t: "Mission of 1 items stored" in t.text)
    back = sdk.mission.download_mission()
    assert [(b.seq, b.x, b.y) for b in back] == [(0, round(ORIGIN[0] * 1e7), round(ORIGIN[1] * 1e7)), (1, *wps[1])]
    with pytest.raises(MissionError) as e:
        mission.download_mission()
    assert e.value.result == MissionResult.UNSUPPORTED
    assert sdk.logged("Waypoint frame 0 not supported")


ARM_IN_SURFACE = r"""
import sys, time
from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.action import Action, ActionError
from mavsdk.plugins.telemetry import FlightMode, Telemetry

sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
sdk.add_any_connection_with_handle(sys.argv[1])
system = sdk.first_autopilot(10.0)
telemetry = Telemetry(system)
deadline = time.monotonic() + 10
while telemetry.flight_mode() != FlightMode.LAND:  # MAVSDK must know the mode first
    assert time.monotonic() < deadline, telemetry.flight_mode()
    time.sleep(0.02)
try:
    Action(system).arm()
    print("arm: SUCCESS", flush=True)
except ActionError as e:
    print(f"arm: {e.result.name}", flush=True)
time.sleep(10)
print("still alive", flush=True)
"""


def test_mavsdk_arming_bugs_on_a_submarine(mavsdk_stack):
    """MAVSDK 4.1 bugs a submarine runs into (ActionImpl in action_impl.cpp), recorded."""
    _, _, gcs, sdk, port = mavsdk_stack()
    assert gcs.interval(ML.MAVLINK_MSG_ID_HEARTBEAT, 10).result == ML.MAV_RESULT_ACCEPTED
    gcs.wait_sim_time(2.0)  # the estimate has converged: a plain arm would be accepted
    # Action.arm_force: SUCCESS, but it sent COMPONENT_ARM_DISARM(param1 0, param2 21196),
    # a forced disarm, which the daemon accepts; the vehicle stays disarmed.
    assert sdk.action.arm_force() == ActionResult.SUCCESS
    forces = sdk.tap.commands(ML.MAV_CMD_COMPONENT_ARM_DISARM)
    assert forces and {(c.param1, c.param2) for c in forces} == {(0.0, 21196.0)}, forces
    assert not gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1).base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED
    assert not sdk.telemetry.armed()

    # Action.arm in SURFACE (ArduSub 9, Copter's LAND to MAVSDK): MAVSDK first switches an
    # ArduPilot in Mission, RTL or Land to Hold; that fails (no submarine table), MAVSDK
    # reports UNKNOWN, sends the arm anyway, and the arm's ACK is a second result for the
    # promise of arm(), which has returned: undefined behaviour, in practice a SIGSEGV or
    # (std::future_error "Promise already satisfied") a SIGABRT. In a child process, then:
    # the vehicle is armed, its ground station gone.
    assert gcs.set_mode("SURFACE").result == ML.MAV_RESULT_ACCEPTED
    child = subprocess.run([sys.executable, "-c", ARM_IN_SURFACE, f"tcpout://127.0.0.1:{port}"],
                           capture_output=True, text=True, timeout=60)
    crash = (-signal.SIGSEGV, -signal.SIGABRT)
    assert child.returncode in crash, (child.returncode, child.stdout, child.stderr[-2000:])
    assert "arm: UNKNOWN" in child.stdout and "still alive" not in child.stdout, child.stdout
    assert NO_SUB_MODES in child.stderr, child.stderr[-2000:]
    print(f"MAVSDK Action.arm in SURFACE: UNKNOWN, then {signal.Signals(-child.returncode).name}")
    hb = gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED)
    assert hb.custom_mode == MODES["SURFACE"]
    assert gcs.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == ML.MAV_RESULT_ACCEPTED
