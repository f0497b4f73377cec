"""MAVSDK-Python 4.1 on a link in PX4's convention (`--gcs tcpin:...,convention=px4`),
with the conftest pymavlink Gcs on the usual ArduSub-convention udpin link beside it.

MAVSDK can set no mode on an ArduPilot submarine (test_mavsdk.py); on this link the
vehicle says MAV_AUTOPILOT_PX4 and MAVSDK's PX4 path, which serves any vehicle type,
does everything: flight modes named, int parameters (bytewise), MissionRaw numbered from
0 without a home, start_mission, mission progress to the end, hold, pause, return to
launch, a refused mode with its reason. The two links see one vehicle: pymavlink reads
ArduSub's numbers for the same modes, parameters and mission."""

import math
import queue
import struct

import pytest
from conftest import MODES
from mavsdk import Autopilot, Vehicle
from mavsdk.plugins.action import ActionError, ActionResult
from mavsdk.plugins.mission import Mission, MissionPlan, MissionResult
from mavsdk.plugins.mission import MissionItem as PlanItem
from mavsdk.plugins.telemetry import FlightMode
from mavsdk_client import ML, arm, direct_command, fields, item, mode_is, north_east, progress_until, start, until
from missions import download

PX4_LINK = "tcpin:127.0.0.1:0,convention=px4"


@pytest.fixture
def px4_stack(stack):
    """`stack` plus a PX4-convention link for MAVSDK: (plant, autopilot, Gcs, Sdk, port)."""
    sdks = []
    yield lambda scenario=None: start(stack, sdks, link=PX4_LINK, scenario=scenario)
    for sdk in sdks:
        sdk.destroy()


def mode_sets(sdk):
    """(param1, param2, param3) of each DO_SET_MODE MAVSDK sent, retransmissions as one."""
    sent = [(c.param1, c.param2, c.param3) for c in sdk.tap.commands(ML.MAV_CMD_DO_SET_MODE)]
    return [c for i, c in enumerate(sent) if i == 0 or c != sent[i - 1]]


def ardusub_mode(gcs):
    return gcs.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1).custom_mode


def test_px4_identity_modes_and_parameters(px4_stack):
    _, _, gcs, sdk, _ = px4_stack()
    system, tel, param = sdk.system, sdk.telemetry, sdk.param
    assert system.autopilot_type() == Autopilot.PX4
    assert system.vehicle_type() == Vehicle.SUBMARINE
    assert gcs.interval(ML.MAVLINK_MSG_ID_HEARTBEAT, 10).result == ML.MAV_RESULT_ACCEPTED
    gcs.wait_sim_time(0.5)  # the modes below need a position estimate
    # Each mode set over the ArduSub link, named by MAVSDK from PX4's custom mode.
    for name, mode in [("MANUAL", FlightMode.MANUAL), ("STABILIZE", FlightMode.STABILIZED),
                       ("ALT_HOLD", FlightMode.ALTCTL), ("POSHOLD", FlightMode.HOLD),
                       ("GUIDED", FlightMode.OFFBOARD), ("SURFACE", FlightMode.LAND)]:
        assert gcs.set_mode(name).result == ML.MAV_RESULT_ACCEPTED, name
        until(mode_is(sdk, mode), f"{name} as {mode.name}", timeout=5)
    # Set by MAVSDK: Action.hold is DO_SET_MODE(CUSTOM, AUTO 4, LOITER 3), POSHOLD.
    sdk.action.hold()
    assert mode_sets(sdk)[-1] == (1.0, 4.0, 3.0), mode_sets(sdk)
    until(lambda: ardusub_mode(gcs) == MODES["POSHOLD"], "POSHOLD on the ArduSub link")
    # A PX4 mode the vehicle does not fly, AUTO.TAKEOFF (4/2): DENIED, the reason in a
    # STATUSTEXT, the mode unchanged. (Action.takeoff on PX4 is MAV_CMD_NAV_TAKEOFF,
    # which a submarine does not support: UNSUPPORTED.)
    ack = direct_command(sdk, ML.MAV_CMD_DO_SET_MODE, 1, 4, 2)
    assert ack["result"] == ML.MAV_RESULT_DENIED, ack
    text = gcs.wait("STATUSTEXT", lambda t: "DO_SET_MODE" in t.text and "param3" in t.text).text
    assert "AUTO 4 with LOITER 3" in text, text
    with pytest.raises(ActionError) as e:
        sdk.action.takeoff()
    assert e.value.result == ActionResult.UNSUPPORTED, e.value
    assert tel.flight_mode() == FlightMode.HOLD

    # INT32 bytewise: MAVSDK's PX4 encoding both ways; pymavlink on the ArduSub link reads
    # the same value C-cast.
    action = param.get_param_int("FS_GCS_ACTION")
    other = 3 if action != 3 else 2
    param.set_param_int("FS_GCS_ACTION", other)
    assert param.get_param_int("FS_GCS_ACTION") == other
    sets = [m for m in sdk.tap.of_type("PARAM_SET") if m.param_id == "FS_GCS_ACTION"]
    bytewise = [struct.unpack("<i", struct.pack("<f", m.param_value))[0] for m in sets]
    assert set(bytewise) == {other}, bytewise
    gcs.send("param_request_read", 1, 1, b"FS_GCS_ACTION", -1)
    assert gcs.wait("PARAM_VALUE", lambda p: p.param_id == "FS_GCS_ACTION").param_value == float(other)
    assert param.get_param_float("REF_VEL_XY") == pytest.approx(0.5)
    print(f"MAVSDK (PX4 link): FS_GCS_ACTION {action} -> {other} sent bytewise {sorted(set(bytewise))}")


def test_px4_mission_start_progress_pause_and_return(px4_stack):
    _, _, gcs, sdk, _ = px4_stack()
    tel, mission, action = sdk.telemetry, sdk.mission, sdk.action
    assert gcs.interval(ML.MAVLINK_MSG_ID_HEARTBEAT, 10).result == ML.MAV_RESULT_ACCEPTED
    assert mission.download_mission() == [], "no mission, and no home item on this link"
    # PX4's numbering: the mission from seq 0, the first item current.
    rel = ML.MAV_FRAME_GLOBAL_RELATIVE_ALT
    items = [
        item(0, rel, ML.MAV_CMD_NAV_WAYPOINT, *north_east(3.0, 0.0), -1.0, current=1),
        item(1, rel, ML.MAV_CMD_NAV_WAYPOINT, *north_east(3.0, 3.0), -1.0),
    ]
    mission.upload_mission(items)
    assert [fields(b) for b in mission.download_mission()] == [fields(i) for i in items]
    # The same mission on the ArduSub link: the home at 0, the items from 1.
    _, back = download(gcs, with_home=True)
    assert [(b["x"], b["y"]) for b in back] == [(i.x, i.y) for i in items], back

    progress = queue.Queue()
    mission.subscribe_mission_progress(lambda p, _: progress.put((p.current, p.total)))
    arm(sdk)
    until(tel.armed, "armed")
    start_ned = tel.position_velocity_ned().position

    # start_mission: DO_SET_MODE(CUSTOM | ARMED, AUTO 4, MISSION 4); AUTO.
    mission.start_mission()
    assert (129.0, 4.0, 4.0) in mode_sets(sdk), mode_sets(sdk)
    until(mode_is(sdk, FlightMode.MISSION), "AUTO as MISSION")
    until(lambda: ardusub_mode(gcs) == MODES["AUTO"], "AUTO on the ArduSub link")
    # pause_mission mid-leg: AUTO.LOITER (POSHOLD), then on again from where it was.
    until(lambda: tel.position_velocity_ned().position.north_m > 1.0, "under way")
    mission.pause_mission()
    until(mode_is(sdk, FlightMode.HOLD), "paused: HOLD")
    assert mission.mission_progress().current == 0
    mission.start_mission()
    until(mode_is(sdk, FlightMode.MISSION), "resumed")

    seen = progress_until(progress, (2, 2), timeout=40)
    # current: 0 on the first waypoint, 1 once it is reached, 2 (= total) at the end.
    currents = [c for c, _ in seen]
    assert currents == sorted(currents) and currents[-2:] == [1, 2] and {t for _, t in seen} == {2}, seen
    until(mission.is_mission_finished, "is_mission_finished")
    until(mode_is(sdk, FlightMode.HOLD), "holding the last point")
    ned = tel.position_velocity_ned().position
    assert math.dist((ned.north_m, ned.east_m, ned.down_m), (3.0, 3.0, 1.0)) < 0.3, ned

    # return_to_launch: DO_SET_MODE(.., AUTO 4, RTL 5): home at depth, then up.
    action.return_to_launch()
    assert mode_sets(sdk)[-1][1:] == (4.0, 5.0)
    until(mode_is(sdk, FlightMode.RETURN_TO_LAUNCH), "RETURN_TO_LAUNCH")
    until(lambda: ardusub_mode(gcs) == MODES["RTL"], "RTL on the ArduSub link")

    def home_on_surface():
        p = tel.position_velocity_ned().position
        near = math.hypot(p.north_m - start_ned.north_m, p.east_m - start_ned.east_m) < 0.5
        return near and p.down_m < 0.1 and p

    end = until(home_on_surface, "at home, on the surface", timeout=40)
    action.disarm()
    until(lambda: not tel.armed(), "disarmed")
    print(f"MAVSDK (PX4 link): progress {seen}, RTL ended at {end.north_m:.2f} {end.east_m:.2f} "
          f"{end.down_m:.2f} m (armed at {start_ned.north_m:.2f} {start_ned.east_m:.2f}); "
          f"DO_SET_MODE sent {mode_sets(sdk)}")


def test_px4_mission_plugin_round_trip(px4_stack):
    """The high-level Mission plugin numbers from 0 with no home, which is this link's
    numbering: its plan goes up whole and comes back the same."""
    _, _, gcs, sdk, _ = px4_stack()
    wps = [north_east(2.0, 0.0), north_east(2.0, 2.0)]
    plan = MissionPlan([PlanItem(latitude_deg=lat * 1e-7, longitude_deg=lon * 1e-7, relative_altitude_m=-1.0,
                                 speed_m_s=math.nan, is_fly_through=False) for lat, lon in wps])
    mission = Mission(sdk.system)
    assert mission.upload_mission(plan) == MissionResult.SUCCESS
    gcs.wait("STATUSTEXT", lambda t: "Mission of 2 items stored" in t.text)
    back = mission.download_mission()
    got = [(round(i.latitude_deg * 1e7), round(i.longitude_deg * 1e7), i.relative_altitude_m) for i in back.mission_items]
    assert got == [(lat, lon, -1.0) for lat, lon in wps], got
