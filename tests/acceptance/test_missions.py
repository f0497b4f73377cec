"""Missions over MAVLink: pymavlink uploads the shipped 6-waypoint survey with
MISSION_ITEM_INT, downloads and compares it field by field, arms, flies it in AUTO and
sees every MISSION_ITEM_REACHED in order; the largest cross-track error comes from the
plant's ground truth. Then uploads that are refused, killed halfway, restarted, or
disturbed by a second ground station, and the `--mission` preload."""

import math
import signal
import time

import pytest
from conftest import CONFIG, Gcs, start_autopilot, write_config, write_scenario
from missions import as_legacy, cross_track, download, local_points, read_waypoints, same_item, truth_rows, upload
from pymavlink import mavutil

M = mavutil.mavlink
SURVEY = CONFIG / "missions" / "survey6.waypoints"
SPEED = 10.0  # lockstep paced at 10x real time, so that pymavlink keeps up


T_AUTO = 12.0  # s of simulation time: AUTO (simulation starts when the autopilot connects)
T_DISTURBANCE = 15.0  # s: Scenario 1's disturbance starts (with the mission under way)


def fly(gcs, plant, truth, items, t_limit=400.0):
    """Arms, AUTO, waits for the end; returns (reached seqs, largest cross-track)."""
    gcs.wait_sim_time(2.0)
    gcs.arm()
    assert gcs.set_mode("POSHOLD").result == M.MAV_RESULT_ACCEPTED
    gcs.wait_sim_time(T_AUTO)
    t_auto = gcs.sim_time()
    assert gcs.set_mode("AUTO").result == M.MAV_RESULT_ACCEPTED
    assert t_auto < T_DISTURBANCE - 0.5, f"AUTO only at {t_auto} s: the machine is too slow for the pacing"
    reached = []
    deadline = time.time() + t_limit / SPEED + 30
    while time.time() < deadline:
        m = gcs.wait(["MISSION_ITEM_REACHED", "HEARTBEAT"], timeout=10)
        if m.get_type() == "MISSION_ITEM_REACHED":
            reached.append(m.seq)
        elif m.custom_mode == 16 and reached:  # POSHOLD at the end
            break
    t_done = gcs.sim_time()
    gcs.wait("STATUSTEXT", lambda s: "Mission complete" in s.text)
    # No thruster is faulty: the fault detector must not say otherwise (a disturbance
    # switched on abruptly is not a thruster fault).
    assert not [t for t in gcs.texts if t.startswith("Thruster")], gcs.texts
    cur = gcs.wait("MISSION_CURRENT")
    assert (cur.total, cur.mission_state) == (len(items), M.MISSION_STATE_COMPLETE), cur
    plant.stop()
    rows = truth_rows(truth, t_auto, t_done)
    start = rows[0][1:]
    path = [start] + local_points(items)
    worst, t_worst = max((cross_track(path, r[1:]), r[0]) for r in rows)
    print(f"AUTO at {t_auto:.2f} s, done at {t_done:.2f} s, largest cross-track {worst:.3f} m at {t_worst:.2f} s")
    end = path[-1]
    final = rows[-1][1:]
    assert math.dist(final, end) < 0.3, (final, end)
    return reached, worst


def upload_download_fly(stack, tmp_path, scenario, config):
    truth = tmp_path / "truth.csv"
    plant, ap, gcs = stack(scenario, config, plant_args=("--speed", str(SPEED), "--truth", str(truth)))
    items = read_waypoints(SURVEY)
    assert upload(gcs, items).type == M.MAV_MISSION_ACCEPTED
    back = download(gcs)
    assert len(back) == len(items)
    for a, b in zip(items, back):
        assert same_item(a, b), (a, b)
    return fly(gcs, plant, truth, items)


def test_survey_in_calm_water(stack, tmp_path):
    reached, worst = upload_download_fly(stack, tmp_path, write_scenario(tmp_path, "dive"), None)
    assert reached == [0, 1, 2, 3, 4, 5]
    print(f"largest cross-track error, calm water (vectored frame): {worst:.3f} m")
    assert worst <= 0.1, worst


def test_survey_under_scenario_1_disturbance(stack, tmp_path):
    # The paper's frame and disturbance (eq 32, s = 200), starting once the mission has.
    scenario = write_scenario(
        tmp_path, "s1_late", base="paper_s1.toml",
        replace=[("duration = 100.0\n", ""), ("scale = 200.0", f"scale = 200.0\nstart = {T_DISTURBANCE}")],
    )
    config = write_config(tmp_path, replace=[(str(CONFIG / "frames/vectored6.toml"), str(CONFIG / "frames/paper.toml"))])
    reached, worst = upload_download_fly(stack, tmp_path, scenario, config)
    assert reached == [0, 1, 2, 3, 4, 5]
    print(f"largest cross-track error, Scenario 1 disturbance (paper frame): {worst:.3f} m")
    assert worst <= 0.3, worst


def test_refused_items_name_the_field_and_keep_the_mission(stack):
    _, _, gcs = stack()
    items = read_waypoints(SURVEY)
    assert upload(gcs, items).type == M.MAV_MISSION_ACCEPTED
    bad = [dict(it) for it in items]
    bad[2] = dict(bad[2], z=-150.0)  # 150 m deep, below max_depth
    assert upload(gcs, bad).type == M.MAV_MISSION_INVALID_PARAM7
    bad = [dict(it) for it in items]
    bad[1] = dict(bad[1], params=[math.nan, 0.25, 0.0, math.nan])
    assert upload(gcs, bad).type == M.MAV_MISSION_INVALID_PARAM1
    bad = [dict(it) for it in items]
    bad[3] = dict(bad[3], x=bad[3]["x"] + 1_000_000)  # 0.1 deg: 11 km north of the origin
    assert upload(gcs, bad).type == M.MAV_MISSION_INVALID_PARAM5_X
    bad = [dict(it) for it in items]
    bad[4] = dict(bad[4], frame=M.MAV_FRAME_BODY_NED)
    assert upload(gcs, bad).type == M.MAV_MISSION_UNSUPPORTED_FRAME
    # Fence and rally uploads are not supported.
    gcs.send("mission_count", 1, 1, 2, M.MAV_MISSION_TYPE_FENCE)
    ack = gcs.wait("MISSION_ACK")
    assert (ack.type, ack.mission_type) == (M.MAV_MISSION_UNSUPPORTED, M.MAV_MISSION_TYPE_FENCE)
    # A legacy float MISSION_ITEM upload is accepted and reads back in the INT encoding.
    assert upload(gcs, items[:3], legacy=True).type == M.MAV_MISSION_ACCEPTED
    back = download(gcs)
    assert len(back) == 3
    for a, b in zip(items[:3], back):
        assert same_item(as_legacy(a), b), f"{a} != {b}"
    # Clearing.
    gcs.send("mission_clear_all", 1, 1, 0)
    assert gcs.wait("MISSION_ACK").type == M.MAV_MISSION_ACCEPTED
    assert download(gcs) == []
    assert gcs.set_mode("AUTO").result == M.MAV_RESULT_DENIED


def test_killed_mid_upload_retried_and_interfered_uploads_stay_consistent(stack, tmp_path):
    state = tmp_path / "state"
    config = write_config(tmp_path)
    plant, ap, gcs = stack(config=config, state_dir=state)
    items = read_waypoints(SURVEY)
    features = read_waypoints(CONFIG / "missions" / "features.waypoints")
    assert upload(gcs, items).type == M.MAV_MISSION_ACCEPTED
    # A ground station that stops answering halfway: the requested item is asked for
    # again every 250 ms, 5 times, then the upload is cancelled; the mission is kept.
    assert upload(gcs, features, stop_after=3) is None
    t0 = time.time()
    repeats = [gcs.wait("MISSION_REQUEST_INT", timeout=2).seq for _ in range(5)]
    assert repeats == [3] * 5, repeats
    ack = gcs.wait("MISSION_ACK", timeout=2)
    assert ack.type == M.MAV_MISSION_OPERATION_CANCELLED and time.time() - t0 < 3.0
    assert all(same_item(a, b) for a, b in zip(items, download(gcs)))
    # A new upload killed halfway: SIGKILL, no chance to clean up.
    assert upload(gcs, features, stop_after=4) is None
    ap.signal(signal.SIGKILL)
    ap.proc.wait(10)
    ap2 = start_autopilot(config, state, plant.port, "--gcs", "tcpin:127.0.0.1:0")
    try:
        gcs = Gcs(ap2.gcs_port)
        back = download(gcs)
        assert len(back) == len(items) and all(same_item(a, b) for a, b in zip(items, back)), back
        # A retry with a new count restarts the upload.
        gcs.send("mission_count", 1, 1, len(features), 0)
        gcs.wait("MISSION_REQUEST_INT", lambda m: m.seq == 0)
        ack = upload(gcs, items[:3])
        assert ack.type == M.MAV_MISSION_ACCEPTED
        assert len(download(gcs)) == 3
        # A second ground station (another link, same system id, as QGroundControl next
        # to MAVProxy) starting an upload meanwhile is denied; the first finishes.
        tcp = int(ap2.wait_line(r"listening on tcpin:127\.0\.0\.1:(\d+)").group(1))
        other = Gcs(url=f"tcp:127.0.0.1:{tcp}")
        gcs.send("mission_count", 1, 1, len(items), 0)
        gcs.wait("MISSION_REQUEST_INT", lambda m: m.seq == 0)
        other.send("mission_count", 1, 1, 2, 0)
        assert other.wait("MISSION_ACK").type == M.MAV_MISSION_DENIED
        ack = upload(gcs, items)
        assert ack.type == M.MAV_MISSION_ACCEPTED
        back = download(other)
        assert len(back) == len(items) and all(same_item(a, b) for a, b in zip(items, back))
        assert (state / "mission.json").exists()
    finally:
        ap2.stop()


def test_a_plan_file_is_preloaded_with_its_home_as_origin(stack, tmp_path):
    config = write_config(tmp_path)
    _, ap, gcs = stack(config=config, autopilot_args=("--mission", str(CONFIG / "missions" / "survey6.plan")))
    back = download(gcs)
    assert [it["command"] for it in back] == [16] * 6 + [20]
    assert back[0]["frame"] == M.MAV_FRAME_GLOBAL_RELATIVE_ALT  # as QGroundControl writes it
    gcs.send("command_long", 1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, 0, 0, 0, 0, 0, 0)
    o = gcs.wait("GPS_GLOBAL_ORIGIN")
    assert (o.latitude, o.longitude) == (432950000, 53700000)
    # SET_GPS_GLOBAL_ORIGIN moves it (and is echoed).
    gcs.send("set_gps_global_origin", 1, 432960000, 53710000, 0, 0)
    o = gcs.wait("GPS_GLOBAL_ORIGIN", lambda o: o.latitude == 432960000)
    assert o.longitude == 53710000


@pytest.mark.parametrize("speed", [SPEED])
def test_mission_current_is_streamed(stack, speed):
    _, _, gcs = stack(plant_args=("--speed", str(speed)))
    cur = gcs.wait("MISSION_CURRENT")
    assert cur.total == 65535 and cur.mission_state == M.MISSION_STATE_NO_MISSION
    assert upload(gcs, read_waypoints(SURVEY)).type == M.MAV_MISSION_ACCEPTED
    cur = gcs.wait("MISSION_CURRENT", lambda c: c.total == 6)
    assert cur.mission_state == M.MISSION_STATE_NOT_STARTED
    gcs.send("mission_set_current", 1, 1, 3)
    assert gcs.wait("MISSION_CURRENT", lambda c: c.seq == 3).total == 6
