"""GUIDED: pymavlink streams eq (34) with its derivatives against the plant under
Scenario 1's disturbance, the daemon flying the paper's scheme and FADSC+NRESO (chosen
by CTRL_SCHEME); the tracking error matches the in-process figure of the same scheme."""

import json
import math
import subprocess
import time

import pytest
from conftest import CONFIG, binary, write_config, write_scenario
from pymavlink import mavutil

T0 = 10.0  # s of simulation time at which the trajectory (and the disturbance) start
DURATION = 100.0
SPEED = 5.0  # lockstep paced at 5x real time, so a Python ground station keeps up
W_PSI = 18.0 / math.pi

# The schemes flown, by CTRL_SCHEME value.
SCHEMES = {"FADSC+FAESO": 0, "FADSC+NRESO": 5}

# Position, velocity and acceleration used; yaw and yaw rate used (type_mask bits 9-11 off).
MASK = 0


def eq34(tau):
    s1, c1 = math.sin(0.1 * tau), math.cos(0.1 * tau)
    s2, c2 = math.sin(0.2 * tau), math.cos(0.2 * tau)
    pos = (s2, c1, s1 + 2 * c2, 0.1 * c1 - 0.1 * s1)
    vel = (0.2 * c2, -0.1 * s1, 0.1 * c1 - 0.4 * s2, -0.01 * s1 - 0.01 * c1)
    acc = (-0.04 * s2, -0.01 * c1, -0.01 * s1 - 0.08 * c2, -0.001 * c1 + 0.001 * s1)
    return pos, vel, acc


def in_process_rmset(tmp_path, scheme):
    out = tmp_path / "paper"
    subprocess.run([binary("paper"), "--out", str(out), "--csv-rate", "0"], check=True, capture_output=True)
    rows = json.loads((out / "paper.json").read_text())["controllers"]
    return next(r["rmset"] for r in rows if r["scenario"] == 1 and r["controller"] == scheme)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_guided_stream_of_eq34_reproduces_the_paper_rmset(stack, tmp_path, scheme):
    scenario = write_scenario(
        tmp_path,
        "s1_late",
        base="paper_s1.toml",
        replace=[("duration = 100.0\n", ""), ("scale = 200.0", f"scale = 200.0\nstart = {T0}")],
    )
    # The paper's plant has no surface: eq (34) rises to z = -3 m.
    config = write_config(tmp_path, replace=[(str(CONFIG / "frames/vectored6.toml"), str(CONFIG / "frames/paper.toml")),
                                             ("min_depth = 0.0", "min_depth = -5.0")])
    truth = tmp_path / "truth.csv"
    plant, ap, gcs = stack(scenario, config, plant_args=("--speed", str(SPEED), "--truth", str(truth)))
    # The paper's controller sees the step from x1(0) = 0 to x1d(0) at once; the daemon
    # shapes it. A ground station flying an aggressive research trajectory raises the
    # shaping limits (the defaults, 0.5 m/s and 0.3 m/s^2, would take seconds to close the
    # initial 2 m offset and dominate eq 40, which integrates from the start).
    for pid, v in [("REF_BW", 3), ("REF_VEL_XY", 2), ("REF_VEL_Z", 2), ("REF_ACC_XY", 10), ("REF_ACC_Z", 10),
                   ("REF_JERK", 100), ("REF_YAW_RATE", 2), ("REF_YAW_ACC", 10)]:
        assert abs(gcs.set_param(pid, v).param_value - v) < 1e-3
    ack = gcs.set_param("CTRL_SCHEME", SCHEMES[scheme], mavutil.mavlink.MAV_PARAM_TYPE_INT32)
    assert ack.param_value == SCHEMES[scheme], ack
    gcs.interval(mavutil.mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 200)
    gcs.wait_sim_time(2.0)
    gcs.arm()
    assert gcs.set_mode("POSHOLD").result == 0
    gcs.wait_sim_time(T0 - 0.5)
    assert gcs.set_mode("GUIDED").result == 0
    # Stream at 50 Hz of simulation time, each setpoint for the latest known instant.
    t_wall0 = None
    last_sent = -1.0
    while True:
        lp = gcs.wait("LOCAL_POSITION_NED")
        t = lp.time_boot_ms / 1000.0
        if t < T0:
            continue
        tau = t - T0
        if tau > DURATION + 0.1:
            break
        if tau - last_sent >= 0.02:
            pos, vel, acc = eq34(tau)
            gcs.send("set_position_target_local_ned", lp.time_boot_ms, 1, 1, mavutil.mavlink.MAV_FRAME_LOCAL_NED,
                     MASK, *pos[:3], *vel[:3], *acc[:3], pos[3], vel[3])
            last_sent = tau
            t_wall0 = t_wall0 or time.time()
    plant.stop()
    # Eq (40) on the ground truth over [T0, T0 + 100].
    total = 0.0
    with truth.open() as f:
        next(f)
        prev_t = None
        for line in f:
            v = [float(x) for x in line.split(",")[:5]]
            t = v[0]
            if t < T0 or t >= T0 + DURATION:
                continue
            pos, _, _ = eq34(t - T0)
            e = [v[1 + i] - pos[i] for i in range(4)]
            e[3] = (e[3] + math.pi) % (2 * math.pi) - math.pi
            dt = 1e-3 if prev_t is None else t - prev_t
            prev_t = t
            total += (e[0] ** 2 + e[1] ** 2 + e[2] ** 2 + W_PSI * e[3] ** 2) * dt
    rmset = math.sqrt(total)
    reference = in_process_rmset(tmp_path, scheme)
    print(f"{scheme}: RMSET over MAVLink {rmset:.3f}, in-process {reference:.3f}")
    assert abs(rmset - reference) <= 0.25 * reference, (rmset, reference)
