"""README's ground-station quick start, run as written.

The daemon is started as the README's main command starts it (`autopilot sim`, the
release binary that `cargo run --release --bin autopilot -- sim` runs, from the
repository root where that command is typed), on its default links: TCP 5760 and
5761 (PX4's convention, for MAVSDK), the ones used here, and UDP out to 14550. No
other acceptance test binds those ports (they all take free ports), and pytest runs
the tests one after the other.
The state directory goes to a temporary XDG_DATA_HOME so that no stored parameter or
mission of the user's own runs is read or changed.

* pymavlink: the first ```python block of the README's "### pymavlink" section, written
  to a file and run with python3; it must print the depth it reached, 2 m.
* MAVSDK: the ```python block of "### MAVSDK", written to a file and run against the
  PX4-convention link (TCP 5761): it must print the origin, a depth near the surface,
  the battery, FS_GCS_ACTION and HOLD (the mode it set).
* MAVProxy: the ```sh block of "### MAVProxy" (the command line) and its ```text block
  (the console commands, typed once the parameters are in), each command's answer
  checked, then the first waypoint of the survey reached in AUTO (MAVProxy's
  `waypoint 2`: items are numbered from 1, 0 being the home). MAVProxy runs in a
  temporary directory holding a link to `config/`, so that the README's relative paths
  resolve as they do from the repository root while its logs stay out of the tree.
"""

import re
import shlex
import shutil
import socket
import subprocess
import sys
import time

import pytest
from conftest import MODES, ROOT, Process, binary
from pymavlink import mavutil

README = ROOT / "README.md"
GCS_TCP = 5760
PX4_TCP = 5761  # the PX4-convention link, MAVSDK's


def section(title):
    """The README's text from the heading `title` to the next heading of any level
    (lines starting with `#` inside fenced blocks are not headings)."""
    out, inside, fenced = [], False, False
    for line in README.read_text().splitlines(keepends=True):
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and re.match(r"#+ ", line):
            if inside:
                break
            inside = line.rstrip("\n").lstrip("#").strip() == title
            continue
        if inside:
            out.append(line)
    assert out, f"README.md has no heading {title!r}"
    return "".join(out)


def blocks(text, lang):
    return re.findall(rf"^```{lang}\n(.*?)^```", text, re.S | re.M)


def port_free(port):
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


@pytest.fixture
def sim(tmp_path, monkeypatch):
    """`autopilot sim` as the README starts it, from a directory that is not the
    checkout (it runs on the configuration embedded in the binary); stopped at the end,
    its log checked for terminal colour codes (stderr is a pipe here)."""
    main = blocks(section("The two commands"), "sh")[0]
    assert "cargo run --release --bin autopilot -- sim" in main, main
    for port in (GCS_TCP, PX4_TCP):
        if not port_free(port):
            pytest.fail(f"TCP {port} is in use (another `autopilot sim`?): the README's quick start needs it")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    ap = Process([binary("autopilot"), "sim"], "autopilot sim", cwd=elsewhere)
    try:
        ap.wait_line(rf"listening on tcpin:127\.0\.0\.1:{GCS_TCP}")
        ap.wait_line(rf"listening on tcpin:127\.0\.0\.1:{PX4_TCP}")
        yield ap
    finally:
        ap.stop()
    log = "".join(ap.stderr)
    assert "autopilot running" in log, log[-2000:]
    assert "\x1b[" not in log, "ANSI colour codes in a log that is not a terminal"


def test_readme_pymavlink_quick_start(sim, tmp_path):
    code = blocks(section("pymavlink"), "python")
    assert code, "no ```python block in README's pymavlink section"
    script = tmp_path / "quick_start.py"
    script.write_text(code[0])
    started = time.time()
    run = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    print(run.stdout, end="")
    assert run.returncode == 0, f"the README's script failed: {run.stderr[-2000:]}"
    m = re.search(r"depth (-?\d+\.\d+) m at t = (\d+\.\d+) s", run.stdout)
    assert m, f"the README's script printed no depth: {run.stdout!r}"
    depth = float(m.group(1))
    assert abs(depth - 2.0) <= 0.055, depth  # within 0.05 m, printed to the centimetre
    print(f"README's pymavlink script: depth {depth} m, {time.time() - started:.1f} s")
    # The vehicle agrees: in ALT_HOLD at 2 m, disarmed by the script's last line.
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{GCS_TCP}", source_system=254)
    try:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
        assert hb is not None and hb.type == mavutil.mavlink.MAV_TYPE_SUBMARINE
        assert hb.custom_mode == MODES["ALT_HOLD"], hb
        assert not hb.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED, hb
        pos = m.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=5)
        assert pos is not None and abs(pos.z - 2.0) < 0.1, pos
    finally:
        m.close()


def test_readme_mavsdk_quick_start(sim, tmp_path):
    code = blocks(section("MAVSDK"), "python")
    assert code, "no ```python block in README's MAVSDK section"
    script = tmp_path / "mavsdk_quick_start.py"
    script.write_text(code[0])
    run = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    print(run.stdout, end="")
    assert run.returncode == 0, f"the README's MAVSDK script failed: {run.stderr[-2000:]}"
    m = re.search(r"(\d+\.\d{5}) (\d+\.\d{5}), depth (-?\d+\.\d+) m, (\d+\.\d) V, FS_GCS_ACTION (\d), HOLD", run.stdout)
    assert m, f"the README's MAVSDK script printed no position line: {run.stdout!r}"
    lat, lon, depth, volts, action = (float(g) for g in m.groups())
    # README's figures: the origin, near the surface, a full pack, FS_GCS_ACTION surface.
    assert (lat, lon) == (43.295, 5.37) and 0.0 <= depth < 0.5, m.group(0)
    assert 16.0 < volts <= 16.8 and action == 1, m.group(0)


# What each README MAVProxy command must answer (a regular expression on MAVProxy's
# output after the command), or None for a command that prints nothing.
MAVPROXY_ANSWERS = {
    "param show FADSC_K1*": r"FADSC_K1_X\s+3\.0\b",
    "param set REF_VEL_XY 0.3": None,
    "param show REF_VEL_XY": r"REF_VEL_XY\s+0\.3",
    "wp load config/missions/survey6.waypoints": r"Got MISSION_ACK: TYPE_MISSION: ACCEPTED",
    "arm throttle": r"Got COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED",
    "mode AUTO": r"Got COMMAND_ACK: DO_SET_MODE: ACCEPTED",
}


def wait_after(proc, start, pattern, timeout):
    """The first stdout line from index `start` on matching `pattern`."""
    rx = re.compile(pattern)
    deadline = time.time() + timeout
    with proc.cond:
        while True:
            for line in proc.lines[start:]:
                if rx.search(line):
                    return line
            left = deadline - time.time()
            if left <= 0 or proc.proc.poll() is not None:
                raise AssertionError(f"{proc.name}: no {pattern!r} within {timeout} s; output {proc.lines[start:][-30:]}")
            proc.cond.wait(left)


def test_readme_mavproxy_quick_start(sim, tmp_path):
    text = section("MAVProxy")
    (command,) = [line for line in blocks(text, "sh")[0].splitlines() if line.strip()]
    typed = [line.strip() for line in blocks(text, "text")[0].splitlines() if line.strip()]
    unknown = [c for c in typed if c not in MAVPROXY_ANSWERS]
    assert not unknown, f"README MAVProxy commands without an expected answer here: {unknown}"
    argv = shlex.split(command)
    assert argv[0] == "mavproxy.py", argv
    exe = shutil.which("mavproxy.py")
    assert exe, "MAVProxy is missing: pip install -r tests/acceptance/requirements.txt"
    (tmp_path / "config").symlink_to(ROOT / "config")
    mp = Process([sys.executable, exe, *argv[1:]], "mavproxy", stdin=True, cwd=tmp_path)
    try:
        wait_after(mp, 0, r"Detected vehicle 1:1", 20)
        wait_after(mp, 0, r"Received \d+ parameters", 60)
        for c in typed:
            start = len(mp.lines)
            mp.write(c)
            answer = MAVPROXY_ANSWERS[c]
            if answer is None:
                time.sleep(1.0)
            else:
                print(f"{c}: {wait_after(mp, start, answer, 20)}")
        # MISSION_CURRENT is 1 (the first item; 0 is the home) from `wp load` on, and
        # moves to 2 when the first waypoint (5 m north, 2 m deep) is reached.
        print(wait_after(mp, start, r"\bwaypoint 2\b", 60))
    finally:
        if mp.proc.poll() is None:
            mp.write("exit")
        mp.stop()
