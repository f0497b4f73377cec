"""MAVLink 2 signing over real sockets against plant-sim.

With a key in the state directory (written by `autopilot signing-key`, mode 0600) every
link requires signing: a pymavlink station with the key flies, and everything it
receives is validly signed; unsigned, forged and replayed frames are all refused,
each counted (`--stats`), and none changes anything. MAVProxy's `signing setup` sets
the key over a trusted link, then flies signed; `signing remove` turns signing off.
The timestamps survive a clean restart and a SIGKILL: a frame recorded before either is
still a replay after it."""

import hashlib
import json
import os
import signal
import socket
import stat
import subprocess
import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import MODES, Gcs, Process, binary, start_autopilot, start_plant, write_config, write_scenario
from missions import download
from test_mavproxy import mavproxy

ML = mavutil.mavlink
PHRASE = "deep-blue-sea"  # one word: MAVProxy splits its commands at spaces
KEY = hashlib.sha256(PHRASE.encode()).digest()


def stamp(offset_s=0.0):
    """The signing time now (10 us since 2015-01-01), `offset_s` from now."""
    return int((time.time() + offset_s - 1420070400) * 1e5)


class Raw:
    """Frames encoded by pymavlink (signed with `key`, or not) and sent on a UDP socket
    of their own, each counted."""

    def __init__(self, port, key=None, system=7, link_id=0, start=None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.to = ("127.0.0.1", port)
        self.mav = mavlink2.MAVLink(None, srcSystem=system, srcComponent=190)
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.link_id = link_id
            self.mav.signing.timestamp = stamp() if start is None else start
        self.sent = 0

    def send(self, msg):
        frame = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        self.resend(frame)
        return frame

    def resend(self, frame):
        self.sock.sendto(frame, self.to)
        self.sent += 1


def state_changes(mav):
    """One of each message that changes the vehicle, as an intruder would send them."""
    return [
        mav.command_long_encode(1, 1, ML.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0),
        mav.command_long_encode(1, 1, ML.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 21196, 0, 0, 0, 0, 0),
        mav.command_long_encode(1, 1, ML.MAV_CMD_DO_SET_MODE, 0, 1, MODES["GUIDED"], 0, 0, 0, 0, 0),
        mav.set_mode_encode(1, 1, MODES["ALT_HOLD"]),
        mav.param_set_encode(1, 1, b"REF_VEL_XY", 1.0, ML.MAV_PARAM_TYPE_REAL32),
        mav.param_set_encode(1, 1, b"FS_GCS_ENABLE", 0.0, ML.MAV_PARAM_TYPE_REAL32),
        mav.mission_count_encode(1, 1, 2, 0),
        mav.mission_clear_all_encode(1, 1, 0),
        mav.set_gps_global_origin_encode(1, 100000000, 100000000, 0),
        mav.set_position_target_local_ned_encode(0, 1, 1, ML.MAV_FRAME_LOCAL_NED, 0b110111111000, 5, 5, 1, 0, 0, 0, 0, 0, 0, 0, 0),
        mav.manual_control_encode(1, 500, 0, 900, 0, 0),
        mav.command_long_encode(1, 1, ML.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 0, -1, 0, 0, 0, 0, 0),
        mav.command_long_encode(1, 1, ML.MAV_CMD_DO_SET_HOME, 0, 1, 0, 0, 0, 0, 0, 0),
        mav.heartbeat_encode(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0),
    ]


def set_key(state):
    out = subprocess.run(
        [binary("autopilot"), "signing-key", "--state-dir", str(state), "--passphrase-file", "-"],
        input=PHRASE + "\n", capture_output=True, text=True, check=True,
    )
    assert "written (mode 0600)" in out.stdout, out
    key_file = state / "signing.key"
    assert stat.S_IMODE(os.stat(key_file).st_mode) == 0o600
    assert bytes.fromhex(key_file.read_text().strip()) == KEY


def param(gcs, name):
    gcs.send("param_request_read", 1, 1, name.encode(), -1)
    return gcs.wait("PARAM_VALUE", lambda p: p.param_id == name).param_value


def ref_vel(gcs):
    """REF_VEL_XY as sent (a 32-bit float on the wire)."""
    return round(param(gcs, "REF_VEL_XY"), 4)


def set_ref_vel(gcs, value):
    """Sets REF_VEL_XY and waits for its confirmation (an earlier PARAM_VALUE of it may
    still be on the way)."""
    gcs.send("param_set", 1, 1, b"REF_VEL_XY", value, ML.MAV_PARAM_TYPE_REAL32)
    gcs.wait("PARAM_VALUE", lambda p: p.param_id == "REF_VEL_XY" and round(p.param_value, 4) == value)


def stats_of(path):
    return json.loads(path.read_text())["signing"]


def test_signing_required_refuses_unsigned_forged_and_replayed(tmp_path):
    state = tmp_path / "state"
    state.mkdir()
    set_key(state)
    stats = tmp_path / "stats.json"
    plant = start_plant(write_scenario(tmp_path, "dive"))
    ap = start_autopilot(write_config(tmp_path), state, plant.port, "--gcs", "tcpin:127.0.0.1:0", "--stats", str(stats))
    try:
        tcp = int(ap.wait_line(r"listening on tcpin:127\.0\.0\.1:(\d+)").group(1))
        owner = Gcs(url=f"tcp:127.0.0.1:{tcp}", key=KEY)
        owner.wait_sim_time(1.5)

        # Unsigned: 5 of each state change from system 7, and from the owner's own id.
        intruder, spoof = Raw(ap.gcs_port), Raw(ap.gcs_port, system=255)
        for _ in range(5):
            for sender in (intruder, spoof):
                for m in state_changes(sender.mav):
                    sender.send(m)
        # Forged: signed with another key, as the owner's system.
        forger = Raw(ap.gcs_port, key=bytes(range(32)), system=255)
        for _ in range(2):
            for m in state_changes(forger.mav):
                forger.send(m)
        # Replayed: a frame validly signed and taken once (REF_VEL_XY 0.6), then sent
        # again 10 times on UDP and 5 times on a TCP link of its own; and a new stream
        # two minutes old.
        recorder = Raw(ap.gcs_port, key=KEY, system=255, link_id=9)
        recorded = recorder.send(recorder.mav.param_set_encode(1, 1, b"REF_VEL_XY", 0.6, ML.MAV_PARAM_TYPE_REAL32))
        deadline = time.time() + 5
        while ref_vel(owner) != 0.6 and time.time() < deadline:
            time.sleep(0.1)
        assert ref_vel(owner) == 0.6, "the signed frame was not taken"
        set_ref_vel(owner, 0.5)
        for _ in range(10):
            recorder.resend(recorded)
        with socket.create_connection(("127.0.0.1", tcp)) as s:
            for _ in range(5):
                s.sendall(recorded)
            time.sleep(0.5)
        stale = Raw(ap.gcs_port, key=KEY, system=255, link_id=10, start=stamp(-120))
        stale.send(stale.mav.param_set_encode(1, 1, b"REF_VEL_XY", 0.9, ML.MAV_PARAM_TYPE_REAL32))
        # A new key over a link that is not trusted: unsigned, then signed by the owner.
        intruder.send(intruder.mav.setup_signing_encode(1, 1, [1] * 32, stamp()))
        owner.send("setup_signing", 1, 1, [2] * 32, stamp())
        time.sleep(1.0)

        # Nothing changed, and the owner heard why.
        hb = owner.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1)
        assert hb.custom_mode == MODES["MANUAL"] and not hb.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED, hb
        assert ref_vel(owner) == 0.5
        assert param(owner, "FS_GCS_ENABLE") == 1.0
        assert download(owner) == []
        text = owner.wait("STATUSTEXT", lambda t: "unsigned frames refused" in t.text).text
        assert "requires signing" in text, text

        # The owner flies, signed, with the key it had: the SETUP_SIGNING changed nothing.
        owner.arm()
        assert owner.set_mode("ALT_HOLD").result == ML.MAV_RESULT_ACCEPTED
        signing = owner.m.mav.signing
        assert signing.goodsig_count > 100 and signing.badsig_count == 0, vars(signing)
    finally:
        ap.stop()
        plant.stop()
    counts = stats_of(stats)
    unsigned = intruder.sent + spoof.sent - 1  # the SETUP_SIGNING is counted on its own
    print(f"signing counters {counts}; sent unsigned {unsigned}, forged {forger.sent}, replayed 15 + 1 stale")
    assert counts["unsigned_refused"] == unsigned == 140
    assert counts["bad_signature"] == forger.sent == 28
    assert counts["replayed"] == 10 + 5 + 1
    assert counts["untrusted_setup"] == 2
    assert counts["signed_sent"] > 100


def test_timestamps_survive_a_clean_restart_and_a_kill(tmp_path):
    state = tmp_path / "state"
    state.mkdir()
    set_key(state)
    scenario = write_scenario(tmp_path, "dive")
    config = write_config(tmp_path)

    def start(stats):
        plant = start_plant(scenario)
        ap = start_autopilot(config, state, plant.port, "--stats", str(stats))
        return plant, ap

    def taken(port, value):
        """A signed PARAM_SET REF_VEL_XY from a recorder, checked taken; its frame."""
        rec = Raw(port, key=KEY, system=255, link_id=3)
        frame = rec.send(rec.mav.param_set_encode(1, 1, b"REF_VEL_XY", value, ML.MAV_PARAM_TYPE_REAL32))
        owner = Gcs(port, key=KEY)
        deadline = time.time() + 15
        while ref_vel(owner) != value:
            assert time.time() < deadline, "the recorded frame was not taken"
            frame = rec.send(rec.mav.param_set_encode(1, 1, b"REF_VEL_XY", value, ML.MAV_PARAM_TYPE_REAL32))
            time.sleep(0.2)
        return frame, owner

    plant, ap = start(tmp_path / "s1.json")
    frame, owner = taken(ap.gcs_port, 0.6)
    ap.stop()
    plant.stop()
    assert json.loads((state / "signing.json").read_text())["clean"] is True

    # After a clean restart the recorded frame is a replay; a fresh one is taken, then
    # the owner sets the value back.
    plant, ap = start(tmp_path / "s2.json")
    Raw(ap.gcs_port).resend(frame)
    frame2, owner = taken(ap.gcs_port, 0.7)
    Raw(ap.gcs_port).resend(frame)
    time.sleep(0.5)
    assert ref_vel(owner) == 0.7
    set_ref_vel(owner, 0.5)
    # Killed: the timestamps on disk are the last periodic save's, marked unclean.
    ap.signal(signal.SIGKILL)
    ap.proc.wait()
    plant.stop()
    assert json.loads((state / "signing.json").read_text())["clean"] is False

    # After the kill, both recorded frames are replays, the second one although it was
    # taken after the last save; the owner's fresh frames are taken once its clock
    # passes the refused window (at most 10 s after that save).
    plant, ap = start(tmp_path / "s3.json")
    try:
        replays = Raw(ap.gcs_port)
        for f in (frame, frame2):
            replays.resend(f)
        owner = Gcs(ap.gcs_port, key=KEY)
        deadline = time.time() + 30
        while True:
            try:
                value = ref_vel(owner)
                break
            except AssertionError:
                assert time.time() < deadline, "the owner's signed frames were never taken"
        assert value == 0.5
        for f in (frame, frame2):
            replays.resend(f)
        time.sleep(0.5)
        assert ref_vel(owner) == 0.5
        owner.arm()
    finally:
        ap.stop()
        plant.stop()
    assert stats_of(tmp_path / "s3.json")["replayed"] >= 4


def test_mavproxy_signing_setup_over_a_trusted_link(tmp_path):
    state = tmp_path / "state"
    scenario = write_scenario(tmp_path, "dive")
    plant = start_plant(scenario)
    ap = start_autopilot(write_config(tmp_path), state, plant.port, "--gcs", "tcpin:127.0.0.1:0,trusted=yes")
    mp = None
    try:
        tcp = int(ap.wait_line(r"listening on tcpin:127\.0\.0\.1:(\d+)").group(1))
        mp = Process(
            mavproxy() + [f"--master=tcp:127.0.0.1:{tcp}", f"--state-basedir={tmp_path}", "--default-modules=signing,mode,param,arm,link"],
            "mavproxy",
            stdin=True,
            cwd=tmp_path,
        )
        mp.wait_line(r"Detected vehicle 1:1")
        mp.write(f"signing setup {PHRASE}")
        mp.wait_line(r"Signing key set over tcp .* \(on disk\)")
        assert bytes.fromhex((state / "signing.key").read_text().strip()) == KEY
        assert stat.S_IMODE(os.stat(state / "signing.key").st_mode) == 0o600

        # MAVProxy flies signed: the parameter list (downloaded signed), a parameter,
        # arming, a mode.
        mp.wait_line(r"Received \d+ parameters", timeout=30)
        mp.write("param set REF_VEL_XY 0.7")
        owner = Gcs(ap.gcs_port, key=KEY)
        owner.wait_sim_time(2.0)
        deadline = time.time() + 10
        while ref_vel(owner) != 0.7:
            assert time.time() < deadline, f"MAVProxy's signed PARAM_SET was not taken: {mp.lines[-30:]} {ap.stderr[-15:]}"
            time.sleep(0.2)
        mp.write("arm throttle")
        owner.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED, timeout=15)
        mp.write("mode ALT_HOLD")
        owner.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.custom_mode == MODES["ALT_HOLD"], timeout=10)
        # An unsigned station is refused on the udpin link.
        Raw(ap.gcs_port).send(Raw(ap.gcs_port).mav.set_mode_encode(1, 1, MODES["MANUAL"]))
        time.sleep(0.5)
        assert owner.wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1).custom_mode == MODES["ALT_HOLD"]

        mp.write("signing remove")
        mp.wait_line(r"Signing disabled \(key removed\)")
        assert not (state / "signing.key").exists()
    finally:
        if mp:
            mp.write("exit")
            mp.stop()
        ap.stop()
        plant.stop()
