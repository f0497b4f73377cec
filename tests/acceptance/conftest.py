"""Acceptance-test harness: real plant-sim and autopilot processes over loopback sockets,
driven by pymavlink as a ground station would drive them.

Binaries come from target/release (README's test command builds them first)."""

import math
import os
import re
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("AUV_BIN_DIR", ROOT / "target" / "release"))
CONFIG = ROOT / "config"

# ArduSub custom modes (what pymavlink's mode_mapping_sub uses).
# ArduSub's numbers, and RTL at ArduCopter's 6 (ArduSub has none; pymavlink's table
# does not name it).
MODES = {"STABILIZE": 0, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "RTL": 6, "SURFACE": 9, "POSHOLD": 16, "MANUAL": 19}


def binary(name):
    path = BIN / name
    if not path.exists():
        pytest.fail(f"{path} is missing: run `cargo build --release` first")
    return str(path)


class Process:
    """A child process whose stdout lines are collected in the background."""

    def __init__(self, args, name, stdin=False, cwd=None):
        self.name = name
        self.lines = []
        self.cond = threading.Condition()
        self.proc = subprocess.Popen(
            args,
            stdin=subprocess.PIPE if stdin else subprocess.DEVNULL,
            cwd=cwd,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "RUST_LOG": os.environ.get("RUST_LOG", "info")},
        )
        self.stderr = []
        threading.Thread(target=self._pump, args=(self.proc.stdout, self.lines), daemon=True).start()
        threading.Thread(target=self._pump, args=(self.proc.stderr, self.stderr), daemon=True).start()

    def _pump(self, stream, sink):
        for line in stream:
            with self.cond:
                sink.append(line.rstrip("\n"))
                self.cond.notify_all()

    def wait_line(self, pattern, timeout=20.0):
        rx = re.compile(pattern)
        deadline = time.time() + timeout
        with self.cond:
            while True:
                for line in self.lines:
                    m = rx.search(line)
                    if m:
                        return m
                left = deadline - time.time()
                if left <= 0 or self.proc.poll() is not None:
                    raise AssertionError(
                        f"{self.name}: no line matching {pattern!r}; stdout {self.lines}, stderr {self.stderr[-20:]}"
                    )
                self.cond.wait(left)

    def write(self, line):
        """A line on the process's standard input (a console command)."""
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def signal(self, sig):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)

    def stop(self, timeout=10.0):
        self.signal(signal.SIGINT)
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def write_scenario(tmp_path, name, base="dive.toml", replace=()):
    """A copy of a shipped scenario with absolute paths and some lines replaced."""
    text = (CONFIG / "scenarios" / base).read_text()
    text = text.replace('"../', f'"{CONFIG}/')
    for old, new in replace:
        assert old in text, f"{old!r} not in {base}"
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def write_config(tmp_path, name="autopilot", replace=()):
    text = (CONFIG / "autopilot.toml").read_text()
    for key in ("vehicle.toml", "frames/vectored6.toml", "controllers.toml", "fdi.toml"):
        text = text.replace(f'"{key}"', f'"{CONFIG / key}"')
    for old, new in replace:
        assert old in text, f"{old!r} not in autopilot.toml"
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def start_plant(scenario, *extra):
    p = Process([binary("plant-sim"), "--scenario", str(scenario), "--listen", "tcpin:127.0.0.1:0", *extra], "plant-sim")
    p.port = int(p.wait_line(r"listening on 127\.0\.0\.1:(\d+)").group(1))
    return p


def start_autopilot(config, state_dir, plant_port=None, *extra):
    plant = f"tcpout:127.0.0.1:{plant_port if plant_port else 9}"
    p = Process(
        [binary("autopilot"), "--config", str(config), "--plant", plant, "--gcs", "udpin:127.0.0.1:0", "--state-dir", str(state_dir), *extra],
        "autopilot",
    )
    p.gcs_port = int(p.wait_line(r"listening on udpin:127\.0\.0\.1:(\d+)").group(1))
    return p


class Gcs:
    """pymavlink as a ground station, with a heartbeat thread that can be stopped."""

    def __init__(self, port=None, url=None, source_system=255, key=None):
        url = url or f"udpout:127.0.0.1:{port}"
        if key is not None:
            # MAVLink 2 from the start: pymavlink switches on the first MAVLink 2 frame
            # it hears by making a new parser, which would forget the key.
            os.environ["MAVLINK20"] = "1"
            mavutil.set_dialect(mavutil.current_dialect)
        self.m = mavutil.mavlink_connection(url, source_system=source_system, source_component=190)
        if key is not None:
            # MAVLink 2 signing: everything sent is signed, and anything received that
            # is not validly signed is refused (pymavlink counts it, never returns it).
            self.m.setup_signing(key, sign_outgoing=True)
        self.beating = True
        self.lock = threading.Lock()
        self.texts = []
        self.statustexts = []
        self._chunks = {}
        threading.Thread(target=self._beat, daemon=True).start()
        self.heartbeat = self.wait("HEARTBEAT", timeout=10)

    def _beat(self):
        while True:
            if self.beating:
                with self.lock:
                    self.m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            time.sleep(0.5)

    def send(self, name, *args):
        with self.lock:
            getattr(self.m.mav, name + "_send")(*args)

    def recv(self, types, timeout=5.0):
        msg = self.m.recv_match(type=types, blocking=True, timeout=timeout)
        return msg

    def wait(self, types, cond=lambda m: True, timeout=10.0):
        types = types if isinstance(types, (list, tuple)) else [types]
        if "STATUSTEXT" in types:
            # Status texts seen while waiting for something else count too.
            for i, m in enumerate(self.statustexts):
                if cond(m):
                    del self.statustexts[i]
                    return m
        deadline = time.time() + timeout
        while time.time() < deadline:
            m = self.m.recv_match(blocking=True, timeout=max(0.01, deadline - time.time()))
            if m is None:
                continue
            if m.get_type() == "STATUSTEXT":
                m = self._whole(m)
                if m is None:
                    continue
                self.texts.append(m.text)
                if "STATUSTEXT" in types and cond(m):
                    return m
                self.statustexts.append(m)
                continue
            if m.get_type() in types and cond(m):
                return m
        raise AssertionError(f"no {types} matching within {timeout} s; statustexts {self.texts[-10:]}")

    def _whole(self, m):
        """A STATUSTEXT reassembled from its chunks (same id, chunk_seq 0, 1, ...; the
        last one shorter than 50 characters), as QGroundControl shows it; None until the
        last chunk."""
        if getattr(m, "id", 0) == 0:
            return m
        parts = self._chunks.setdefault(m.id, [])
        parts.append(m.text)
        if len(m.text) == 50:
            return None
        del self._chunks[m.id]
        m.text = "".join(parts)
        return m

    def command(self, cmd, *params, confirmation=0):
        p = list(params) + [0.0] * (7 - len(params))
        self.send("command_long", 1, 1, cmd, confirmation, *p)
        return self.wait("COMMAND_ACK", lambda a: a.command == cmd)

    def set_param(self, pid, value, ptype=mavutil.mavlink.MAV_PARAM_TYPE_REAL32):
        self.send("param_set", 1, 1, pid.encode(), float(value), ptype)
        return self.wait("PARAM_VALUE", lambda p: p.param_id == pid)

    def set_mode(self, name):
        return self.command(mavutil.mavlink.MAV_CMD_DO_SET_MODE, mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODES[name])

    def interval(self, msg_id, hz):
        return self.command(mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)

    def sim_time(self, timeout=5.0):
        return self.wait("LOCAL_POSITION_NED", timeout=timeout).time_boot_ms / 1000.0

    def wait_sim_time(self, t, timeout=60.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.sim_time() >= t:
                return
        raise AssertionError(f"simulation time did not reach {t} s")

    def arm(self, timeout=20.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            ack = self.command(mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            if ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED:
                return
            time.sleep(0.05)
        raise AssertionError(f"arming refused: {self.texts[-5:]}")


@pytest.fixture
def stack(tmp_path):
    """Starts plant-sim and the autopilot; stops both at the end."""
    procs = []

    def start(scenario=None, config=None, plant_args=(), autopilot_args=(), state_dir=None):
        scenario = scenario or write_scenario(tmp_path, "dive")
        config = config or write_config(tmp_path)
        plant = start_plant(scenario, *plant_args)
        procs.append(plant)
        ap = start_autopilot(config, state_dir or tmp_path / "state", plant.port, *autopilot_args)
        procs.append(ap)
        return plant, ap, Gcs(ap.gcs_port)

    yield start
    for p in reversed(procs):
        p.stop()


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi
