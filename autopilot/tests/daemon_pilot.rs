//! The sticks in the hold modes (ArduSub's semantics), through the daemon's pure core in
//! the loop with the in-process plant, time simulated: in ALT_HOLD the throttle moves
//! the depth target at PILOT_SPEED_DN / PILOT_SPEED_UP, in POSHOLD the surge stick moves
//! the horizontal target along the heading at PILOT_SPEED, in STABILIZE the yaw stick
//! turns the heading at 45 deg/s x ACRO_YAW_P; each within its acceleration and jerk,
//! held where the reference comes to rest; stale sticks hold; the depth limits clamp.

use autopilot::daemon::io::{GcsInput, Out, SetpointUse, Sticks};
use autopilot::daemon::modes::FlightMode;
use guidance::Reference;

mod common;

use common::Rig;

/// Full stick is 1 (x surge, y sway, z heave down, r yaw), 0 neutral.
fn sticks(x: f64, y: f64, z: f64, r: f64) -> Sticks {
    Sticks {
        x: Some(x),
        y: Some(y),
        z: Some(z),
        r: Some(r),
    }
}

const NEUTRAL: Sticks = Sticks {
    x: Some(0.0),
    y: Some(0.0),
    z: Some(0.0),
    r: Some(0.0),
};

fn param(r: &mut Rig, id: &str, value: f64) {
    r.outs.clear();
    r.gcs(GcsInput::ParamSet {
        id: id.into(),
        value: value as f32,
    });
    assert!(
        r.outs
            .iter()
            .any(|o| matches!(o, Out::ParamValue { id: i, value: v, .. }
            if i == id && *v == f64::from(value as f32))),
        "{id} = {value}: {:?}",
        r.texts()
    );
}

/// Armed in `mode`, the reference settled from the mode's entry.
fn armed_in(mode: FlightMode) -> Rig {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    r.arm();
    r.mode(mode);
    r.run(8.0);
    r
}

/// `s` streamed at 20 Hz for `seconds`, then (`release`) neutral: the reference at
/// every millisecond.
fn fly(r: &mut Rig, s: Sticks, seconds: f64) -> Vec<Reference> {
    let mut refs = Vec::new();
    for k in 0..(seconds * 1000.0).round() as usize {
        if k % 50 == 0 {
            r.gcs(GcsInput::Sticks(s));
        }
        r.run(0.001);
        refs.push(r.ap.debug_reference());
    }
    refs
}

/// The largest |velocity|, |acceleration| and |jerk| of axis `i` over `refs` (1 ms).
fn peaks(refs: &[Reference], i: usize) -> [f64; 3] {
    let mut top = [0.0f64; 3];
    for w in refs.windows(2) {
        top[0] = top[0].max(w[1].vel[i].abs());
        top[1] = top[1].max(w[1].acc[i].abs());
        top[2] = top[2].max((w[1].acc[i] - w[0].acc[i]).abs() / 1e-3);
    }
    top
}

#[test]
fn alt_hold_full_down_moves_the_depth_at_pilot_speed_dn_then_holds() {
    let mut r = armed_in(FlightMode::AltHold);
    // PILOT_SPEED_DN 25 cm/s (PILOT_SPEED_UP stays 20): the down rate is DN's.
    param(&mut r, "PILOT_SPEED_DN", 25.0);
    let start = r.ap.debug_reference();
    let mut refs = fly(&mut r, sticks(0.0, 0.0, 1.0, 0.0), 2.0);
    let at_release = r.ap.debug_reference().pos[2] - start.pos[2];
    refs.extend(fly(&mut r, NEUTRAL, 3.0));
    let stopped = r.ap.debug_reference();
    r.run(5.0);
    let held = r.ap.debug_reference();
    // The ramp: jerk REF_JERK 0.5 m/s^3, PILOT_ACCEL_Z 1 m/s^2 not reached, so it takes
    // T = 2 sqrt(v / J) to full speed and as long to stop; by the release the depth
    // lags the rate by v T / 2, which the stop gives back.
    let (v, jerk) = (0.25f64, 0.5);
    let ramp = 2.0 * (v / jerk).sqrt();
    let moved = stopped.pos[2] - start.pos[2];
    let [top_v, top_a, top_j] = peaks(&refs, 2);
    println!(
        "ALT_HOLD full down 2 s: {at_release:.4} m at release (v (2 - T/2) = {:.4}), \
         {moved:.4} m once stopped (v 2 s = {:.4}); peaks {top_v:.4} m/s, {top_a:.4} m/s^2, \
         {top_j:.4} m/s^3",
        v * (2.0 - ramp / 2.0),
        v * 2.0
    );
    assert!((at_release - v * (2.0 - ramp / 2.0)).abs() < 0.005);
    assert!((moved - v * 2.0).abs() < 0.005, "{moved}");
    assert!(
        top_v <= v * (1.0 + 1e-6),
        "never faster than PILOT_SPEED_DN"
    );
    assert!(top_a <= 1.0, "within PILOT_ACCEL_Z");
    // The ramp's jerk is REF_JERK; where it switches, the shaper catching up on the
    // ramp's changes of acceleration adds up to 40 % for some tens of milliseconds.
    assert!(top_j <= jerk * 1.45, "about REF_JERK");
    assert!(
        (held.pos[2] - stopped.pos[2]).abs() < 1e-4,
        "held where it came to rest"
    );
    assert!(held.vel[2].abs() < 1e-5);
    assert!(
        (held.pos[3] - start.pos[3]).abs() < 1e-9,
        "the heading is not moved"
    );
    let depth = r.plant.state().eta[2];
    assert!(
        (depth - held.pos[2]).abs() < 0.02,
        "the vehicle is there: {depth}"
    );
    // Full up: PILOT_SPEED_UP (20 cm/s).
    let refs = fly(&mut r, sticks(0.0, 0.0, 0.0, 0.0), 0.1);
    assert!(peaks(&refs, 2)[0] < 1e-5, "neutral: nothing moves");
    let refs = fly(&mut r, sticks(0.0, 0.0, -1.0, 0.0), 2.0);
    let top_up = refs.iter().map(|x| -x.vel[2]).fold(0.0, f64::max);
    println!("full up: {top_up:.4} m/s");
    assert!(top_up <= 0.2 * (1.0 + 1e-6) && top_up > 0.19);
}

#[test]
fn poshold_forward_stick_moves_along_the_heading_and_holds() {
    let mut r = armed_in(FlightMode::AltHold);
    let z_and_yaw = SetpointUse {
        pos: [false, false, true],
        yaw: true,
        ..Default::default()
    };
    r.setpoint([0.0, 0.0, 1.0], 1.0, z_and_yaw);
    r.run(15.0);
    r.mode(FlightMode::PosHold);
    r.run(8.0);
    let start = r.ap.debug_reference();
    let heading = r.plant.state().eta[3];
    let mut refs = fly(&mut r, sticks(1.0, 0.0, 0.0, 0.0), 2.0);
    refs.extend(fly(&mut r, NEUTRAL, 4.0));
    let stopped = r.ap.debug_reference();
    r.run(3.0);
    let held = r.ap.debug_reference();
    let (dn, de) = (stopped.pos[0] - start.pos[0], stopped.pos[1] - start.pos[1]);
    let (dist, bearing) = (dn.hypot(de), de.atan2(dn));
    let top = refs
        .iter()
        .map(|x| x.vel[0].hypot(x.vel[1]))
        .fold(0.0, f64::max);
    println!(
        "POSHOLD forward 2 s at heading {heading:.4} rad: moved {dist:.4} m toward {bearing:.4} rad, \
         top speed {top:.4} m/s"
    );
    assert!(
        (bearing - heading).abs() < 0.01,
        "along the heading, not north"
    );
    assert!(
        (dist - 0.5 * 2.0).abs() < 0.01,
        "PILOT_SPEED 50 cm/s for 2 s"
    );
    assert!(top <= 0.5 * (1.0 + 1e-6));
    assert!((stopped.pos[2] - start.pos[2]).abs() < 1e-6, "depth kept");
    assert!((stopped.pos[3] - start.pos[3]).abs() < 1e-6, "heading kept");
    assert!(
        (held.pos - stopped.pos).norm() < 1e-4,
        "held where it stopped"
    );
    let s = r.plant.state();
    let off = (s.eta[0] - held.pos[0]).hypot(s.eta[1] - held.pos[1]);
    assert!(off < 0.02, "the vehicle holds there: {off} m off");
}

#[test]
fn stabilize_yaw_stick_turns_at_the_bounded_rate_and_holds() {
    let mut r = armed_in(FlightMode::Stabilize);
    let start = r.ap.debug_reference();
    let mut refs = fly(&mut r, sticks(0.0, 0.0, 0.0, 1.0), 4.0);
    refs.extend(fly(&mut r, NEUTRAL, 4.0));
    let stopped = r.ap.debug_reference();
    r.run(4.0);
    let held = r.ap.debug_reference();
    let [top_rate, top_acc, _] = peaks(&refs, 3);
    let rate = std::f64::consts::FRAC_PI_4; // ACRO_YAW_P 1: 45 deg/s at full stick
    let turned = stopped.pos[3] - start.pos[3];
    println!(
        "STABILIZE full yaw 4 s: top rate {top_rate:.4} rad/s (45 deg/s = {rate:.4}), \
         top acceleration {top_acc:.4} rad/s^2, turned {turned:.4} rad (rate x 4 s = {:.4})",
        rate * 4.0
    );
    assert!(top_rate <= rate * (1.0 + 1e-6) && top_rate > rate * 0.999);
    // The ramp is within REF_YAW_ACC; the shaper's catching up on its changes of
    // acceleration adds a little.
    assert!(top_acc <= 0.5 * 1.02, "within REF_YAW_ACC");
    assert!((turned - rate * 4.0).abs() < 0.01);
    assert!(
        (held.pos[3] - stopped.pos[3]).abs() < 1e-4,
        "the heading is held"
    );
    let heading = r.plant.state().eta[3];
    assert!(
        (model::wrap_angle(heading - held.pos[3])).abs() < 0.02,
        "the vehicle faces it: {heading}"
    );
}

#[test]
fn stale_sticks_are_neutral_and_the_vehicle_holds() {
    // One full-down MANUAL_CONTROL, then none: stale after MAN_TIMEOUT (0.5 s)...
    let mut stale = armed_in(FlightMode::AltHold);
    let start = stale.ap.debug_reference();
    stale.gcs(GcsInput::Sticks(sticks(0.0, 0.0, 1.0, 0.0)));
    stale.run(4.0);
    let stopped = stale.ap.debug_reference();
    stale.run(3.0);
    let held = stale.ap.debug_reference();
    // ...is the same as full down for 0.5 s, then neutral.
    let mut released = armed_in(FlightMode::AltHold);
    let other = released.ap.debug_reference();
    released.gcs(GcsInput::Sticks(sticks(0.0, 0.0, 1.0, 0.0)));
    released.run(0.501);
    released.gcs(GcsInput::Sticks(NEUTRAL));
    released.run(3.499);
    let moved = stopped.pos[2] - start.pos[2];
    let expected = released.ap.debug_reference().pos[2] - other.pos[2];
    println!(
        "one stick then none: moved {moved:.5} m (0.5 s of stick: {expected:.5} m), then held"
    );
    assert!(moved > 0.05 && (moved - expected).abs() < 1e-3);
    assert!((held.pos - stopped.pos).norm() < 1e-4, "held");
    assert!(held.vel[2].abs() < 1e-5);
}

#[test]
fn the_depth_limits_clamp_the_throttle_and_say_so_once() {
    let mut r = Rig::new("dive.toml");
    r.run(1.5);
    param(&mut r, "DEPTH_MAX", 0.5);
    r.arm();
    r.mode(FlightMode::AltHold);
    r.run(1.0);
    let refs = fly(&mut r, sticks(0.0, 0.0, 1.0, 0.0), 5.0);
    let deepest = refs.iter().map(|x| x.pos[2]).fold(f64::MIN, f64::max);
    let end = r.ap.debug_reference().pos[2];
    let said = |r: &Rig, what: &str| r.texts().iter().filter(|t| t.contains(what)).count();
    println!("full down 5 s, DEPTH_MAX 0.5 m: deepest {deepest:.5} m, ends at {end:.5} m");
    assert!(deepest <= 0.5, "never past DEPTH_MAX: {deepest}");
    assert!(end > 0.498, "stopped at it: {end}");
    assert_eq!(said(&r, "DEPTH_MAX 0.50 m"), 1, "{:?}", r.texts());
    // Up to the surface (limits.min_depth 0) and on.
    let refs = fly(&mut r, sticks(0.0, 0.0, -1.0, 0.0), 5.0);
    let shallowest = refs.iter().map(|x| x.pos[2]).fold(f64::MAX, f64::min);
    let end = r.ap.debug_reference().pos[2];
    println!("full up 5 s: shallowest {shallowest:.5} m, ends at {end:.5} m");
    // The target stops on the surface; the reference, a hair past it while the shaper
    // catches up, at most 0.1 mm.
    assert!(shallowest >= -1e-4 && end < 0.002, "{shallowest} {end}");
    assert_eq!(said(&r, "shallowest depth 0.00 m"), 1, "{:?}", r.texts());
    // Released and pushed again: said again, still clamped.
    fly(&mut r, NEUTRAL, 1.0);
    fly(&mut r, sticks(0.0, 0.0, -1.0, 0.0), 1.0);
    assert_eq!(said(&r, "shallowest depth 0.00 m"), 2);
    assert!(r.ap.debug_reference().pos[2] >= -1e-4);
}
