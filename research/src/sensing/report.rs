//! The tables of the sensing campaign (markdown) and every run (JSON).

use std::fmt::Write as _;

use super::rule::Calibration;
use super::run::Figures;
use super::studies::{Feed, Job, LOSSES, Plan, detection};
use crate::campaign::quantile;

/// Issue 12's station-keeping targets: horizontal RMS, max, depth RMS (m), heading RMS
/// (deg).
pub const TARGETS: [f64; 4] = [0.15, 0.5, 0.02, 1.0];

fn feed_name(f: Feed) -> String {
    match f {
        Feed::Ideal => "ideal pose".into(),
        Feed::Realistic(s) => format!("realistic, fix {s} m"),
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

type Pairs<'a> = Vec<(&'a Job, &'a Figures)>;

fn select<'a>(jobs: &'a [Job], figs: &'a [Figures], keep: impl Fn(&Job) -> bool) -> Pairs<'a> {
    jobs.iter().zip(figs).filter(|(j, _)| keep(j)).collect()
}

fn col(p: &Pairs, f: impl Fn(&Figures) -> f64) -> Vec<f64> {
    p.iter().map(|(_, x)| f(x)).collect()
}

/// The rule's calibration.
pub fn calibration(md: &mut String, cal: &Calibration, plan: &Plan) {
    md.push_str(&format!(
        "## The navigator's velocity random walk (tuning seeds {:?})\n\n\
         Mean horizontal RMS of the fused estimate against truth at fix 0.2 m, FADSC+FAESO, \
         per `horizontal.velocity_noise` of the accelerometer-aided model (m^2/s^3; the \
         crate's default 5e-4, the noise rule's value):\n\n",
        plan.tuning
    ));
    for (name, k) in [
        ("station keeping (vectored frame)", 0),
        ("paper_observers_s50 (paper frame)", 1),
    ] {
        let grid: Vec<String> = cal.velocity_noise_grid[k]
            .iter()
            .map(|(q, h)| format!("{q}: {h:.4}"))
            .collect();
        let _ = writeln!(
            md,
            "* {name}: {}; picked {}.",
            grid.join(", "),
            cal.velocity_noise[k]
        );
    }
    md.push('\n');
    let _ = writeln!(
        md,
        "## The FAESO's error range (the rule, `research::sensing::rule`)\n\n\
         Tuning seeds {:?}: RMS of the FAESO's filtered innovation (x) {:.3e} m under \
         realistic sensing at 0.2 m, {:.3e} m ideal; kappa = {:.4}.\n\n\
         | fix sigma (m) | fused 1-sigma sigma_p (m) | FAESO error range (m, rad) |\n|---:|---:|---|",
        plan.tuning, cal.innovation_real, cal.innovation_ideal, cal.kappa
    );
    for &(s, p) in &cal.sigma_p {
        let r = cal.range(s);
        let _ = writeln!(md, "| {s} | {p:.4} | [{:.4e}, {:.4e}] |", r[0], r[1]);
    }
    md.push('\n');
}

/// Station keeping.
pub fn station(md: &mut String, jobs: &[Job], figs: &[Figures]) {
    md.push_str(
        "## 1. Station keeping, 2 m deep, 0.3 m/s current, 120 s (truth, t = 20-140 s)\n\n\
         Mean over the seeds (worst seed in brackets).\n\n\
         | feed | horizontal RMS (m) | horizontal max (m) | depth RMS (m) | heading RMS (deg) \
         | fed pose error: horizontal / depth (m) / heading (deg) RMS | nav 1-sigma (m) \
         | fixes refused / delivered |\n|---|---|---|---|---|---|---|---|\n",
    );
    let realistic = Feed::Realistic(super::studies::SHIPPED_SIGMA);
    let mut targets = String::new();
    for (feed, label) in [
        (Feed::Ideal, "FADSC+FAESO"),
        (realistic, "FADSC+FAESO"),
        (realistic, super::studies::CV_STATION),
        (realistic, super::studies::TILT_STATION),
    ] {
        let p = select(jobs, figs, |j| j.feed == feed && j.label == label);
        if p.is_empty() {
            continue;
        }
        let name = match label {
            super::studies::CV_STATION => {
                format!("{}, constant-velocity navigator", feed_name(feed))
            }
            super::studies::TILT_STATION => {
                format!("{}, tilt from each accelerometer sample", feed_name(feed))
            }
            _ => feed_name(feed),
        };
        let h = col(&p, |f| f.horizontal_rms);
        let m = col(&p, |f| f.horizontal_max);
        let z = col(&p, |f| f.depth_rms);
        let psi = col(&p, |f| f.heading_rms_deg);
        let refused: u64 = p.iter().map(|(_, f)| f.chain.fixes_refused).sum();
        let delivered: u64 = p.iter().map(|(_, f)| f.chain.fixes).sum();
        let _ = writeln!(
            md,
            "| {} | {:.4} ({:.4}) | {:.4} ({:.4}) | {:.4} ({:.4}) | {:.3} ({:.3}) \
             | {:.4} / {:.4} / {:.3} | {:.4} | {refused} / {delivered} |",
            name,
            mean(&h),
            max(&h),
            mean(&m),
            max(&m),
            mean(&z),
            max(&z),
            mean(&psi),
            max(&psi),
            mean(&col(&p, |f| f.feed_horizontal_rms)),
            mean(&col(&p, |f| f.feed_depth_rms)),
            mean(&col(&p, |f| f.feed_heading_rms_deg)),
            mean(&col(&p, |f| f.nav_sigma_mean)),
        );
        if feed == realistic && label == "FADSC+FAESO" {
            let worst = [max(&h), max(&m), max(&z), max(&psi)];
            let names = [
                "horizontal RMS",
                "horizontal max",
                "depth RMS",
                "heading RMS",
            ];
            let verdict: Vec<String> = (0..4)
                .map(|i| {
                    let ok = if worst[i] <= TARGETS[i] {
                        "holds"
                    } else {
                        "fails"
                    };
                    format!("{} <= {}: {ok}", names[i], TARGETS[i])
                })
                .collect();
            let seeds: Vec<String> = p
                .iter()
                .map(|(j, f)| {
                    format!(
                        "{}: {:.3} / {:.3}",
                        j.seed, f.horizontal_rms, f.horizontal_max
                    )
                })
                .collect();
            targets = format!(
                "\nTargets on the worst seed: {}.\n\nPer seed, horizontal RMS / max (m): {}.\n",
                verdict.join("; "),
                seeds.join(", ")
            );
        }
    }
    md.push_str(&targets);
    md.push('\n');
}

/// Section 5.1.
pub fn observers(md: &mut String, jobs: &[Job], figs: &[Figures], plan: &Plan) {
    md.push_str("## 2. Section 5.1: RMSEO (eq 33, N s^1/2), mean over the seeds\n\n");
    let mut feeds = vec![Feed::Ideal];
    feeds.extend(plan.sigmas.iter().map(|&s| Feed::Realistic(s)));
    let labels = [
        "FxLESO",
        "FxHESO",
        "FAESO",
        "FAESO (rule)",
        super::studies::CV_OBSERVER,
    ];
    for scale in crate::paper::OBSERVER_SCALES {
        let name = format!("paper_observers_s{scale}");
        let _ = write!(md, "s = {scale}\n\n| observer |");
        for &f in &feeds {
            let _ = write!(md, " {} |", feed_name(f));
        }
        md.push_str(" mean bandwidth x at each (rad/s) |\n|---|");
        md.push_str(&"---:|".repeat(feeds.len()));
        md.push_str("---|\n");
        for l in labels {
            let _ = write!(md, "| {l} |");
            let mut bws = Vec::new();
            for &f in &feeds {
                let p = select(jobs, figs, |j| {
                    j.scenario == name && j.feed == f && j.label == l
                });
                if p.is_empty() {
                    md.push_str(" - |");
                    bws.push("-".to_string());
                } else {
                    let _ = write!(md, " {:.1} |", mean(&col(&p, |x| x.rmseo)));
                    bws.push(format!("{:.1}", mean(&col(&p, |x| x.mean_bandwidth_x))));
                }
            }
            let _ = writeln!(md, " {} |", bws.join(" / "));
        }
        md.push('\n');
        for &s in &plan.sigmas {
            let f = Feed::Realistic(s);
            let of = |l: &str| {
                col(
                    &select(jobs, figs, |j| {
                        j.scenario == name && j.feed == f && j.label == l
                    }),
                    |x| x.rmseo,
                )
            };
            let (lo, hi, faeso, rule) =
                (of("FxLESO"), of("FxHESO"), of("FAESO"), of("FAESO (rule)"));
            let wins = |v: &[f64]| {
                (0..v.len())
                    .filter(|&i| v[i] < lo[i] && v[i] < hi[i])
                    .count()
            };
            let best = mean(&lo).min(mean(&hi));
            let _ = writeln!(
                md,
                "* fix {s} m: FAESO (rule) {:.1} against the better fixed observer {:.1} \
                 ({:+.1} %): beats both on {}/{} seeds; FAESO with the paper's range: {}/{}.",
                mean(&rule),
                best,
                100.0 * (mean(&rule) / best - 1.0),
                wins(&rule),
                rule.len(),
                wins(&faeso),
                faeso.len()
            );
        }
        md.push('\n');
    }
}

/// Scenarios 1-3.
pub fn schemes(md: &mut String, jobs: &[Job], figs: &[Figures]) {
    md.push_str(
        "## 3. RMSET after 10 s (eq 40 over t >= 10 s, m s^1/2), mean over the seeds\n\n\
         Realistic: fix 0.2 m, every FAESO on the rule's range.\n\n\
         | scheme | S1 ideal | S1 realistic | S2 ideal | S2 realistic | S3 ideal | S3 realistic |\n\
         |---|---:|---:|---:|---:|---:|---:|\n",
    );
    for scheme in crate::paper::SCHEMES {
        let _ = write!(md, "| {scheme} |");
        for n in 1..=3 {
            for feed in [Feed::Ideal, Feed::Realistic(super::studies::SHIPPED_SIGMA)] {
                let p = select(jobs, figs, |j| {
                    j.scenario == format!("paper_s{n}") && j.feed == feed && j.label == scheme
                });
                let sat = p.iter().any(|(_, f)| f.saturated_steps > 0);
                let _ = write!(
                    md,
                    " {:.3}{} |",
                    mean(&col(&p, |f| f.rmset_after_10s)),
                    if sat { " (sat)" } else { "" }
                );
            }
        }
        md.push('\n');
    }
    md.push_str("\n(sat): a thruster reached its limit in at least one seed.\n\n");
}

/// The fault detector.
pub fn faults(md: &mut String, jobs: &[Job], figs: &[Figures]) {
    md.push_str(
        "## 4. The fault detector, fed what the loop is fed\n\n\
         | setting | feed | fault-free runs with a declaration (declarations) | loss | declared \
         | delay p50 / p95 (s) | isolated right | wrong thruster |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut settings: Vec<String> = jobs.iter().map(|j| j.scenario.clone()).collect();
    settings.dedup();
    for s in settings {
        for feed in [Feed::Ideal, Feed::Realistic(super::studies::SHIPPED_SIGMA)] {
            let p = select(jobs, figs, |j| j.scenario == s && j.feed == feed);
            let healthy: Vec<_> = p.iter().filter(|(j, _)| j.fault.is_none()).collect();
            let fa: Vec<usize> = healthy
                .iter()
                .map(|(j, f)| detection(j, f).false_alarms)
                .collect();
            let alarm = format!(
                "{}/{} ({})",
                fa.iter().filter(|&&n| n > 0).count(),
                fa.len(),
                fa.iter().sum::<usize>()
            );
            for loss in LOSSES {
                let d: Vec<_> = p
                    .iter()
                    .filter(|(j, _)| j.fault.is_some_and(|f| f.1 == loss))
                    .map(|(j, f)| detection(j, f))
                    .collect();
                let delays: Vec<f64> = d.iter().filter_map(|x| x.delay).collect();
                let q = |x| quantile(&delays, x).map_or("-".into(), |v| format!("{v:.2}"));
                let _ = writeln!(
                    md,
                    "| {s} | {} | {alarm} | {:.0} % | {}/{} | {} / {} | {}/{} | {} |",
                    feed_name(feed),
                    loss * 100.0,
                    delays.len(),
                    d.len(),
                    q(0.5),
                    q(0.95),
                    d.iter().filter(|x| x.correct).count(),
                    d.len(),
                    d.iter().filter(|x| x.wrong).count()
                );
            }
        }
    }
    md.push('\n');
}

/// Every run as JSON.
pub fn json(study: &str, jobs: &[Job], figs: &[Figures]) -> Vec<serde_json::Value> {
    jobs.iter()
        .zip(figs)
        .map(|(j, f)| {
            let det = j.setup.fdi.map(|_| detection(j, f));
            serde_json::json!({
                "study": study,
                "label": j.label,
                "scenario": j.scenario,
                "feed": feed_name(j.feed),
                "seed": j.seed,
                "fault": j.fault.map(|(k, l, t)| serde_json::json!({"thruster": k + 1, "loss": l, "at": t})),
                "rmset": f.rmset,
                "rmset_after_10s": f.rmset_after_10s,
                "rmseo": f.rmseo,
                "mean_bandwidth_x": f.mean_bandwidth_x,
                "innovation_rms_x": f.innovation_rms_x,
                "horizontal_rms": f.horizontal_rms,
                "horizontal_max": f.horizontal_max,
                "depth_rms": f.depth_rms,
                "heading_rms_deg": f.heading_rms_deg,
                "feed_horizontal_rms": f.feed_horizontal_rms,
                "feed_depth_rms": f.feed_depth_rms,
                "feed_heading_rms_deg": f.feed_heading_rms_deg,
                "nav_sigma_mean": f.nav_sigma_mean,
                "saturated_steps": f.saturated_steps,
                "settle_s": f.settle_s,
                "declarations": f.diagnoses.len(),
                "false_alarms": det.map(|d| d.false_alarms),
                "delay": det.and_then(|d| d.delay),
                "isolated_right": det.map(|d| d.correct),
                "fixes": f.chain.fixes,
                "fixes_refused": f.chain.fixes_refused,
                "fixes_missing": f.chain.fixes_missing,
                "fixes_reacquired": f.chain.reacquired,
            })
        })
        .collect()
}
