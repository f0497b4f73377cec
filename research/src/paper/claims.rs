//! The claims of Section 5, checked against the reproduction's figures.

use serde::Serialize;

use super::SCHEMES;
use super::rows::{ControllerRow, ObserverRow};

/// One claim and the verdict.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Claim {
    /// Short identifier.
    pub id: String,
    /// Section of the paper.
    pub section: String,
    /// The claim, as the issue states it.
    pub statement: String,
    /// Whether the figures of this run support it.
    pub holds: bool,
    /// The figures behind the verdict.
    pub evidence: String,
}

fn claim(id: &str, section: &str, statement: &str, holds: bool, evidence: String) -> Claim {
    Claim {
        id: id.into(),
        section: section.into(),
        statement: statement.into(),
        holds,
        evidence,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b
}

/// Evaluates every claim; a claim whose figures are missing does not hold.
pub fn evaluate(obs: &[ObserverRow], ctl: &[ControllerRow]) -> Vec<Claim> {
    let o = |scale: u32, name: &str| {
        obs.iter()
            .find(|r| r.scale == scale && r.observer == name)
            .map_or(f64::NAN, |r| r.rmseo)
    };
    let c = |n: u8, name: &str| ctl.iter().find(|r| r.scenario == n && r.controller == name);
    let mut out = Vec::new();

    // Section 5.1: like the low-bandwidth ESO under small disturbance, like the
    // high-bandwidth one under large disturbance.
    for (id, scale, like, beats) in [
        ("5.1-small", 50, "FxLESO", "FxHESO"),
        ("5.1-large", 300, "FxHESO", "FxLESO"),
    ] {
        let (f, l, b) = (o(scale, "FAESO"), o(scale, like), o(scale, beats));
        out.push(claim(
            id,
            "5.1",
            &format!("at s = {scale} FAESO's RMSEO is within 10% of {like}'s and below {beats}'s"),
            rel(f, l) <= 0.10 && f < b,
            format!(
                "FAESO {f:.2}, {like} {l:.2} ({:+.1}%), {beats} {b:.2}",
                100.0 * (f - l) / l
            ),
        ));
    }

    for (id, what, pick) in [
        (
            "5.2-rmset",
            "RMSET",
            (|r: &ControllerRow| r.rmset) as fn(&ControllerRow) -> f64,
        ),
        ("5.2-int", "INT", |r: &ControllerRow| r.int),
    ] {
        let mut holds = true;
        let mut ev = Vec::new();
        for n in 1..=3u8 {
            let best = SCHEMES
                .iter()
                .filter_map(|s| c(n, s).map(|r| (pick(r), *s)))
                .fold((f64::INFINITY, ""), |a, b| if b.0 < a.0 { b } else { a });
            holds &= best.1 == "FADSC+FAESO";
            let own = c(n, "FADSC+FAESO").map_or(f64::NAN, pick);
            ev.push(format!(
                "S{n}: lowest {} {:.3} ({}), FADSC+FAESO {own:.3}",
                what, best.0, best.1
            ));
        }
        out.push(claim(
            id,
            "5.2",
            &format!("in every scenario FADSC+FAESO has the lowest {what} of the five"),
            holds,
            ev.join("; "),
        ));
    }

    let (a, f) = (
        c(1, "ASTSMC").map_or(f64::NAN, |r| r.int),
        c(1, "FADSC+FAESO").map_or(f64::NAN, |r| r.int),
    );
    out.push(claim(
        "5.2-astsmc-int",
        "5.2.1",
        "in Scenario 1 ASTSMC's INT is at least twice FADSC+FAESO's",
        a >= 2.0 * f,
        format!("ASTSMC {a:.0}, FADSC+FAESO {f:.0}, ratio {:.2}", a / f),
    ));

    let change = |name: &str| {
        let v: Vec<f64> = (1..=3)
            .map(|n| c(n, name).map_or(f64::NAN, |r| r.rmset))
            .collect();
        let s1 = v[0];
        let worst = v[1..]
            .iter()
            .map(|x| x / s1 - 1.0)
            .fold(f64::NEG_INFINITY, f64::max);
        let spread = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            / v.iter().cloned().fold(f64::INFINITY, f64::min)
            - 1.0;
        (v, worst, spread)
    };
    let (fv, fworst, fspread) = change("FADSC+FAESO");
    let (dv, dworst, _) = change("DSC+ESO");
    out.push(claim(
        "5.2-robustness",
        "5.2.3",
        "FADSC+FAESO's RMSET changes by at most 25% across the three scenarios while \
         DSC+ESO's degrades more",
        fspread <= 0.25 && dworst > fworst,
        format!(
            "FADSC+FAESO {:.3}/{:.3}/{:.3} (spread {:.1}%, worst change from S1 {:+.1}%); \
             DSC+ESO {:.3}/{:.3}/{:.3} (worst change from S1 {:+.1}%)",
            fv[0],
            fv[1],
            fv[2],
            100.0 * fspread,
            100.0 * fworst,
            dv[0],
            dv[1],
            dv[2],
            100.0 * dworst
        ),
    ));
    out
}
