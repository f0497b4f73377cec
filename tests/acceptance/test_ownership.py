"""Ground-station ownership over real sockets, as ArduPilot's SYSID_MYGCS and
SYSID_ENFORCE: with enforcement on, a second station (system 7, on its own TCP link) can
read but changes nothing, each refusal answered and said; the owner (255) flies; and
only the owner's heartbeat keeps the GCS failsafe off."""

import time

from conftest import MODES, Gcs, write_config
from missions import download
from pymavlink import mavutil

ML = mavutil.mavlink


def test_only_the_owner_changes_the_vehicle_and_keeps_the_failsafe_off(stack, tmp_path):
    config = write_config(tmp_path, replace=[("enforce = false", "enforce = true")])
    _, ap, owner = stack(config=config, autopilot_args=("--gcs", "tcpin:127.0.0.1:0"))
    port = int(ap.wait_line(r"listening on tcpin:127\.0\.0\.1:(\d+)").group(1))
    other = Gcs(url=f"tcp:127.0.0.1:{port}", source_system=7)
    owner.wait_sim_time(1.5)  # converged: the owner could arm

    # Reads stay open: a parameter, the mission, a message on request.
    other.send("param_request_read", 1, 1, b"FS_GCS_ENABLE", -1)
    assert other.wait("PARAM_VALUE", lambda p: p.param_id == "FS_GCS_ENABLE").param_value == 1.0
    assert download(other) == []
    assert other.command(ML.MAV_CMD_REQUEST_MESSAGE, ML.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == ML.MAV_RESULT_ACCEPTED

    # Every change from system 7 is refused, answered as its protocol allows, and said.
    refused = [
        other.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 1),
        other.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196),
        other.set_mode("GUIDED"),
        other.command(ML.MAV_CMD_SET_MESSAGE_INTERVAL, ML.MAVLINK_MSG_ID_HEARTBEAT, -1),
        other.command(ML.MAV_CMD_DO_SET_HOME, 1),
    ]
    assert [a.result for a in refused] == [ML.MAV_RESULT_DENIED] * len(refused), refused
    # PARAM_SET: PARAM_ERROR PERMISSION_DENIED (pymavlink 2.4.50 cannot decode it), then
    # the unchanged value.
    for name, value, was in [("FS_GCS_ENABLE", 0.0, 1.0), ("REF_VEL_XY", 1.0, 0.5), ("SYSID_ENFORCE", 0.0, 1.0)]:
        other.send("param_set", 1, 1, name.encode(), value, ML.MAV_PARAM_TYPE_REAL32)
        p = other.wait("PARAM_VALUE", lambda p, n=name: p.param_id == n)
        assert p.param_value == was, (name, p)
    other.send("mission_count", 1, 1, 2, 0)
    assert other.wait("MISSION_ACK").type == ML.MAV_MISSION_DENIED
    other.send("mission_clear_all", 1, 1, 0)
    assert other.wait("MISSION_ACK").type == ML.MAV_MISSION_DENIED
    text = other.wait("STATUSTEXT", lambda t: "SYSID_ENFORCE" in t.text).text
    assert "from system 7 refused" in text and "the owner is 255" in text, text
    for name, value in [("FS_GCS_ENABLE", 1.0), ("SYSID_ENFORCE", 1.0)]:
        owner.send("param_request_read", 1, 1, name.encode(), -1)
        assert owner.wait("PARAM_VALUE", lambda p, n=name: p.param_id == n).param_value == value, name
    hb = owner.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1)
    assert not hb.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED and hb.custom_mode == MODES["MANUAL"], hb

    # The owner flies: arm, ALT_HOLD.
    owner.arm()
    assert owner.set_mode("ALT_HOLD").result == ML.MAV_RESULT_ACCEPTED
    # Its heartbeat stops; system 7's goes on, and does not keep the failsafe off.
    owner.beating = False
    t0 = time.monotonic()
    text = owner.wait("STATUSTEXT", lambda t: "GCS heartbeat lost" in t.text, timeout=15).text
    elapsed = time.monotonic() - t0
    assert 4.0 < elapsed < 8.0, elapsed  # FS_GCS_TIMEOUT 5 s after the owner's last heartbeat
    print(f"{len(refused) + 5} changes from system 7 refused; failsafe {elapsed:.1f} s after the owner went quiet: {text}")


def test_a_udpin_link_serves_every_station_that_sends_to_it(stack):
    """Each sender to a udpin link is a station of its own: a second one neither takes
    the first one's telemetry nor gets the answers meant for it."""
    _, ap, first = stack()
    second = Gcs(ap.gcs_port, source_system=254)
    second.send("param_request_read", 1, 1, b"REF_VEL_XY", -1)
    assert second.wait("PARAM_VALUE", lambda p: p.param_id == "REF_VEL_XY").param_value == 0.5
    deadline = time.monotonic() + 2.5
    beats = {id(first): 0, id(second): 0}
    while time.monotonic() < deadline:
        for g in (first, second):
            m = g.m.recv_match(type=["HEARTBEAT", "PARAM_VALUE"], blocking=False)
            if m is None:
                continue
            if m.get_type() == "PARAM_VALUE":
                assert g is second, "the answer went to the station that asked only"
            elif m.get_srcSystem() == 1:
                beats[id(g)] += 1
        time.sleep(0.01)
    assert beats[id(first)] >= 2 and beats[id(second)] >= 2, beats
