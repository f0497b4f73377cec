#!/usr/bin/env python3
"""SIGKILL soak of the persistence guarantee: start plant-sim and the daemon on one state
directory, make a change (a PARAM_SET, or a mission upload, alternately), SIGKILL the
daemon the instant its confirmation (PARAM_VALUE, MISSION_ACK ACCEPTED) arrives, and
check the file. Counts confirmed values lost, files that do not parse, and temporary
files before each start and after its sweep (0 expected), over `--kills` kills.

    python3 tests/soak/kill_loop.py --kills 200

Needs the release binaries (`cargo build --release`; AUV_BIN_DIR as for the acceptance
tests) and pymavlink. Not part of CI (a few minutes); tests/acceptance/test_persistence.py
runs a short form."""

import argparse
import json
import signal
import struct
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "acceptance"))
from conftest import Gcs, start_autopilot, start_plant, write_config, write_scenario  # noqa: E402
from missions import ORIGIN, upload  # noqa: E402


def f32(v):
    return struct.unpack("<f", struct.pack("<f", v))[0]


def main():
    ap_ = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap_.add_argument("--kills", type=int, default=200)
    args = ap_.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="kill-loop-"))
    state = tmp / "state"
    scenario, config = write_scenario(tmp, "dive"), write_config(tmp)
    plant = start_plant(scenario)
    lost = corrupt = temps = left = 0
    t0 = time.monotonic()
    try:
        for k in range(args.kills):
            temps += len(list(state.glob("*.tmp*"))) if state.exists() else 0
            ap = start_autopilot(config, state, plant.port)
            left += len(list(state.glob("*.tmp*")))  # after the start's sweep
            gcs = Gcs(ap.gcs_port)
            try:
                if k % 2 == 0:
                    value = f32(0.1 + 0.001 * (k % 500))
                    answer = gcs.set_param("REF_VEL_XY", value)
                    ap.signal(signal.SIGKILL)
                    ap.proc.wait(timeout=10)
                    assert answer.param_value == value
                    try:
                        stored = json.loads((state / "params.json").read_text())
                        lost += stored.get("REF_VEL_XY") != value
                    except (OSError, ValueError):
                        corrupt += 1
                else:
                    x = round(ORIGIN[0] * 1e7) + k
                    wp = dict(frame=3, command=16, current=0, autocontinue=1, params=[0.0] * 4,
                              x=x, y=round(ORIGIN[1] * 1e7), z=-0.5)
                    ack = upload(gcs, [wp])
                    ap.signal(signal.SIGKILL)
                    ap.proc.wait(timeout=10)
                    assert ack.type == 0, ack
                    try:
                        stored = json.loads((state / "mission.json").read_text())
                        lost += [i["x"] for i in stored["mission"]["items"]] != [x]
                    except (OSError, ValueError, KeyError):
                        corrupt += 1
            finally:
                ap.stop()
            if (k + 1) % 20 == 0:
                print(f"{k + 1} kills: lost {lost}, corrupt {corrupt}, temporary files {temps} before "
                      f"a start, {left} after", flush=True)
    finally:
        plant.stop()
    print(json.dumps(dict(kills=args.kills, confirmed_lost=lost, corrupt_files=corrupt,
                          temporary_files_before_start=temps, temporary_files_left=left,
                          seconds=round(time.monotonic() - t0, 1))))
    return 1 if lost or corrupt or left else 0


if __name__ == "__main__":
    sys.exit(main())
