"""MAVSDK-Python 4.1 as a ground station in the acceptance tests: a relay (`Tap`) that
decodes what MAVSDK sends, one MAVSDK instance with its plugins (`Sdk`), `start` for a
stack with a MAVSDK link, and small helpers. Used by test_mavsdk.py (the ArduSub
convention) and test_mavsdk_px4.py (a link in PX4's convention)."""

import json
import math
import queue
import socket
import threading
import time

from missions import ORIGIN
from mavsdk import ComponentType, Configuration, Mavsdk, log_subscribe, log_unsubscribe
from mavsdk.plugins.action import Action, ActionError, ActionResult
from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage
from mavsdk.plugins.mission_raw import MissionItem, MissionRaw
from mavsdk.plugins.param import Param
from mavsdk.plugins.telemetry import Telemetry
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

ML = mavutil.mavlink
SPEED = 10.0  # lockstep paced at 10x real time: short tests, and CPU left for MAVSDK's threads
EARTH_RADIUS = 6378137.0


def until(probe, what, timeout=10.0, every=0.02):
    """Polls `probe` until it returns something truthy; fails with `what` at the deadline."""
    deadline = time.monotonic() + timeout
    while True:
        v = probe()
        if v:
            return v
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(every)


class Tap:
    """A TCP relay from MAVSDK to the daemon's tcpin link that decodes every frame MAVSDK
    sends before passing it on (so a frame is recorded before its answer can come back)."""

    def __init__(self, daemon_port):
        self.daemon_port = daemon_port
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.parser = mavlink2.MAVLink(None)
        self.parser.robust_parsing = True
        self.sent = []
        self.lock = threading.Lock()
        self.socks = [self.server]
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        try:
            client, _ = self.server.accept()
            daemon = socket.create_connection(("127.0.0.1", self.daemon_port))
        except OSError:
            return
        self.socks += [client, daemon]
        for s in (client, daemon):
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        threading.Thread(target=self._pipe, args=(daemon, client, False), daemon=True).start()
        self._pipe(client, daemon, True)

    def _pipe(self, src, dst, decode):
        try:
            while data := src.recv(65536):
                if decode:
                    msgs = [m for m in self.parser.parse_buffer(data) or [] if m.get_type() != "BAD_DATA"]
                    with self.lock:
                        self.sent += msgs
                dst.sendall(data)
        except OSError:
            pass
        finally:
            self.close()

    def commands(self, command=None):
        """The COMMAND_LONG and COMMAND_INT MAVSDK sent (of `command`, if given)."""
        with self.lock:
            return [m for m in self.sent if m.get_type() in ("COMMAND_LONG", "COMMAND_INT")
                    and (command is None or m.command == command)]

    def of_type(self, name):
        with self.lock:
            return [m for m in self.sent if m.get_type() == name]

    def close(self):
        for s in self.socks:
            try:
                s.close()
            except OSError:
                pass


class Sdk:
    """One MAVSDK instance connected to the daemon through a Tap, its plugins, its log."""

    def __init__(self, daemon_port):
        self.log = []
        self.log_lock = threading.Lock()

        def on_log(level, message, file, line):
            with self.log_lock:
                self.log.append((level, message))
            return False  # keep MAVSDK's own printing (pytest captures it)

        log_subscribe(on_log)
        self.tap = Tap(daemon_port)
        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        self.mavsdk.add_any_connection_with_handle(f"tcpout://127.0.0.1:{self.tap.port}")  # raises if it fails
        self.system = self.mavsdk.first_autopilot(10.0)
        assert self.system is not None, "MAVSDK found no autopilot on the daemon's TCP link"
        self.telemetry = Telemetry(self.system)
        self.param = Param(self.system)
        self.mission = MissionRaw(self.system)
        self.action = Action(self.system)
        self.direct = MavlinkDirect(self.system)

    def logged(self, text):
        with self.log_lock:
            return [m for _, m in self.log if text in m]

    def destroy(self):
        self.mavsdk.destroy()
        log_unsubscribe()
        self.tap.close()


def start(stack, sdks, link="tcpin:127.0.0.1:0", scenario=None, plant_args=("--speed", str(SPEED))):
    """A stack with a MAVSDK link `link` (port 0: the daemon prints `listening on
    tcpin:127.0.0.1:PORT`), MAVSDK connected to it: (plant, autopilot, Gcs, Sdk, port)."""
    plant, ap, gcs = stack(scenario=scenario, plant_args=plant_args, autopilot_args=("--gcs", link))
    port = int(ap.wait_line(r"listening on tcpin:127\.0\.0\.1:(\d+)").group(1))
    sdk = Sdk(port)
    sdks.append(sdk)
    assert sdk.system.get_system_id() == 1
    return plant, ap, gcs, sdk, port


def arm(sdk, timeout=20.0):
    """Action.arm until accepted: DENIED ("estimate not converged") for the first second
    of simulated time."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            sdk.action.arm()
            return
        except ActionError as e:
            if e.result != ActionResult.COMMAND_DENIED or time.monotonic() > deadline:
                raise
        time.sleep(0.05)


def mode_is(sdk, mode):
    return lambda: sdk.telemetry.flight_mode() == mode


def item(seq, frame, command, x, y, z, current=0, params=(0.0, 0.0, 0.0, 0.0)):
    return MissionItem(seq, frame, command, current, 1, *params, x, y, z, ML.MAV_MISSION_TYPE_MISSION)


def north_east(n, e):
    """lat, lon (1e-7 deg) n, e metres from the origin (the daemon's flat earth)."""
    lat = ORIGIN[0] + math.degrees(n / EARTH_RADIUS)
    lon = ORIGIN[1] + math.degrees(e / (EARTH_RADIUS * math.cos(math.radians(ORIGIN[0]))))
    return round(lat * 1e7), round(lon * 1e7)


def fields(it):
    return (it.seq, it.frame, it.command, it.current, it.autocontinue, it.param1, it.param2, it.param3,
            it.param4, it.x, it.y, it.z, it.mission_type)


def direct_command(sdk, command, *params):
    """COMMAND_LONG through MavlinkDirect.send_command (retransmitted until a final
    COMMAND_ACK); the ACK's fields."""
    p = {f"param{i + 1}": (params[i] if i < len(params) else 0.0) for i in range(7)}
    msg = MavlinkMessage("COMMAND_LONG", 0, 0, 1, 1, json.dumps(
        dict(target_system=1, target_component=1, command=command, confirmation=0, **p)))
    return json.loads(sdk.direct.send_command(msg).fields_json)


def progress_until(progress, last, timeout):
    """(current, total) from a mission-progress queue until `last` arrives; fails with
    what was seen at the deadline."""
    seen = []
    deadline = time.monotonic() + timeout
    while not seen or seen[-1] != last:
        left = deadline - time.monotonic()
        assert left > 0, f"mission progress {seen}"
        try:
            seen.append(progress.get(timeout=left))
        except queue.Empty:
            pass
    return seen
