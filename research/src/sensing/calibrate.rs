//! Calibration on the tuning seeds: the navigator's velocity random walk (of its
//! accelerometer-aided model), then the constant of the FAESO's error-range rule
//! ([`super::rule`]). The constant-velocity model is kept as an ablation
//! ([`super::studies::ablation`]) at the values the same calibration picked for it.

use plant_sim::Scenario;

use super::rule::{self, Calibration};
use super::studies::{
    Feed, Inputs, Job, Plan, SHIPPED_SIGMA, STATION_SETTLE, STATION_WINDOW, Track, run_jobs,
};

/// The grid of the accelerometer-aided navigator's velocity random walk (m^2/s^3) the
/// calibration picks from (the navigation crate's default, 5e-4, the noise rule's
/// value, among them; docs/navigation.md).
pub const VELOCITY_NOISE_GRID: [f64; 8] = [1e-5, 3e-5, 1e-4, 3e-4, 5e-4, 1e-3, 3e-3, 1e-2];

/// Picks the navigator's velocity random walk on the tuning seeds: the value of
/// [`VELOCITY_NOISE_GRID`] whose fused estimate is closest to the truth (mean
/// horizontal RMS of the pose fed, from 10 s on, or from `STATION_SETTLE` in station
/// keeping) at the shipped fix noise, FADSC+FAESO with the paper's range, on `sc`
/// tracking `track`. A navigation criterion: no observer's figure enters it. Returns
/// it with every grid point's figure.
pub fn pick_velocity_noise(
    inp: &Inputs,
    plan: &Plan,
    sc: &Scenario,
    track: Track,
) -> Result<(f64, Vec<(f64, f64)>), crate::Error> {
    let spec = inp.paper.controller("FADSC+FAESO")?;
    let mut jobs = Vec::new();
    for q in VELOCITY_NOISE_GRID {
        let mut i = inp.clone();
        i.nav.horizontal.velocity_noise = q;
        i.nav_paper.horizontal.velocity_noise = q;
        for &seed in &plan.tuning {
            let feed = Feed::Realistic(SHIPPED_SIGMA);
            let mut setup = match track {
                Track::Station => {
                    let mut s = i.setup(sc, &spec, feed, seed, STATION_SETTLE + STATION_WINDOW);
                    s.measure_from = STATION_SETTLE;
                    s
                }
                Track::Paper => i.setup(sc, &spec, feed, seed, plan.duration),
            };
            setup.fdi = None;
            jobs.push(Job {
                label: format!("{q}"),
                scenario: sc.name.clone(),
                feed,
                seed,
                setup,
                track,
                fault: None,
            });
        }
    }
    let figs = run_jobs(
        &jobs,
        plan.threads,
        "navigator velocity noise (tuning seeds)",
    );
    let per: Vec<(f64, f64)> = VELOCITY_NOISE_GRID
        .iter()
        .map(|q| {
            let l = format!("{q}");
            let v = jobs
                .iter()
                .zip(&figs)
                .filter(|(j, _)| j.label == l)
                .map(|(_, f)| f.feed_horizontal_rms);
            (*q, mean(v))
        })
        .collect();
    let best = per
        .iter()
        .copied()
        .filter(|p| p.1.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or(per[0]);
    Ok((best.0, per))
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

/// Calibrates on the tuning seeds: the navigator's velocity random walk
/// ([`pick_velocity_noise`], set in `inp.nav`), then the rule's constant (Section 5.1's
/// two scenarios, FADSC+FAESO with the paper's range) and sigma_p at every fix noise.
pub fn calibrate(inp: &mut Inputs, plan: &Plan) -> Result<Calibration, crate::Error> {
    let station = inp.station.clone();
    let (qs, gs) = pick_velocity_noise(inp, plan, &station, Track::Station)?;
    let paper = inp.paper.scenario("paper_observers_s50")?;
    let (qp, gp) = pick_velocity_noise(inp, plan, &paper, Track::Paper)?;
    inp.nav.horizontal.velocity_noise = qs;
    inp.nav_paper.horizontal.velocity_noise = qp;
    let (velocity_noise, velocity_noise_grid) = ([qs, qp], [gs, gp]);
    let inp = &*inp;
    let spec = inp.paper.controller("FADSC+FAESO")?;
    let mut jobs = Vec::new();
    let mut feeds = vec![Feed::Ideal];
    feeds.extend(plan.sigmas.iter().map(|&s| Feed::Realistic(s)));
    for scale in crate::paper::OBSERVER_SCALES {
        let name = format!("paper_observers_s{scale}");
        let sc = inp.paper.scenario(&name)?;
        for &feed in &feeds {
            for &seed in &plan.tuning {
                jobs.push(Job {
                    label: "FAESO".into(),
                    scenario: name.clone(),
                    feed,
                    seed,
                    setup: inp.setup(&sc, &spec, feed, seed, plan.duration),
                    track: Track::Paper,
                    fault: None,
                });
            }
        }
    }
    let figs = run_jobs(&jobs, plan.threads, "calibration (tuning seeds)");
    let of = |feed: Feed| {
        jobs.iter()
            .zip(&figs)
            .filter(move |(j, _)| j.feed == feed)
            .map(|(_, f)| f)
    };
    let rms = |feed: Feed| mean(of(feed).map(|f| f.innovation_rms_x.powi(2))).sqrt();
    let sigma_p: Vec<(f64, f64)> = plan
        .sigmas
        .iter()
        .map(|&s| (s, mean(of(Feed::Realistic(s)).map(|f| f.nav_sigma_mean))))
        .collect();
    let (real, ideal) = (rms(Feed::Realistic(SHIPPED_SIGMA)), rms(Feed::Ideal));
    let cal = Calibration {
        velocity_noise,
        velocity_noise_grid,
        kappa: 0.0,
        innovation_real: real,
        innovation_ideal: ideal,
        sigma_p,
    };
    Ok(Calibration {
        kappa: rule::kappa(real, ideal, cal.sigma_p(SHIPPED_SIGMA)),
        ..cal
    })
}
