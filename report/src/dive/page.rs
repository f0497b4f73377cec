//! The report's `index.html`: a summary, how times are aligned, the figures (each
//! linked to its SVG), the events, the mode changes and the mission plans.

use std::fmt::Write;

use mavlink::dialects::common::MavState;

use super::extract::Dive;
use super::figures::{self, FILES};
use super::truth::Row;
use super::{Options, Plan};

/// What the page is made of.
pub(crate) struct Input<'a> {
    pub opts: &'a Options,
    pub dive: &'a Dive,
    pub truth: Option<&'a [Row]>,
    pub plans: &'a [Plan],
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1000px;margin:1em auto;padding:0 1em}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 8px;\
text-align:left;vertical-align:top}th{background:#f3f3f3}img{max-width:100%;border:1px solid #ddd}\
.fault{color:#b00}.notice{color:#c60}.note{color:#444}";

/// The flight modes by ArduSub's `custom_mode` number, as the daemon names them.
fn mode_name(n: u32) -> String {
    let name = match n {
        0 => "STABILIZE",
        1 => "ACRO",
        2 => "ALT_HOLD",
        3 => "AUTO",
        4 => "GUIDED",
        6 => "RTL",
        7 => "CIRCLE",
        9 => "SURFACE",
        16 => "POSHOLD",
        19 => "MANUAL",
        _ => return format!("mode {n}"),
    };
    name.into()
}

fn state_name(s: MavState) -> String {
    format!("{s:?}")
        .trim_start_matches("MAV_STATE_")
        .to_string()
}

/// `text` with `&`, `<`, `>` and `"` escaped for HTML.
fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// A Unix time (us) as `YYYY-MM-DD HH:MM:SS.mmm` UTC.
pub(crate) fn utc(unix_us: u64) -> String {
    let secs = unix_us / 1_000_000;
    let ms = unix_us % 1_000_000 / 1000;
    // Days since 1970-01-01 to a civil date (Hinnant's algorithm, era of 400 years).
    let z = (secs / 86_400) as i64 + 719_468;
    let (era, doe) = (z.div_euclid(146_097), z.rem_euclid(146_097));
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let s = secs % 86_400;
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02}.{ms:03}",
        s / 3600,
        s % 3600 / 60,
        s % 60
    )
}

/// How the time axis was made, for the page.
fn time_note(i: &Input) -> String {
    if i.dive.vehicle_time {
        let truth = if i.truth.is_some() {
            " The truth CSV's <code>t</code> is plant-sim's simulation time, the same \
             clock in lockstep: it is drawn as it is, without any offset."
        } else {
            ""
        };
        format!(
            "Times are <b>vehicle time</b> (s): the daemon stamps LOCAL_POSITION_NED, \
             ATTITUDE, POSITION_TARGET_LOCAL_NED and NAMED_VALUE_FLOAT with \
             <code>time_boot_ms</code> = the latest measurement's <code>time_usec</code>, \
             plant-sim's simulation time in lockstep.{truth} HEARTBEAT and STATUSTEXT carry \
             no vehicle time: they are placed by interpolating their log time (the tlog's \
             Unix timestamp) between the LOCAL_POSITION_NED records around them (within \
             one telemetry period), and at the first or last one's time outside them. \
             SERVO_OUTPUT_RAW is drawn at its <code>time_usec</code> (vehicle us)."
        )
    } else {
        "Times are <b>seconds of log (wall) time since the first record</b>: vehicle \
         time went back by more than 1 s in this log (a restarted plant or a re-based \
         sensor clock), or no LOCAL_POSITION_NED was logged, so it cannot order the \
         records. The truth CSV is not drawn against time (its clock is vehicle time); \
         the truth track is still drawn."
            .into()
    }
}

fn summary(out: &mut String, i: &Input) {
    let d = i.dive;
    let row = |out: &mut String, k: &str, v: String| {
        let _ = writeln!(out, "<tr><th>{k}</th><td>{v}</td></tr>");
    };
    out.push_str("<table>\n");
    let logs: Vec<String> = i
        .opts
        .logs
        .iter()
        .map(|p| esc(&p.display().to_string()))
        .collect();
    row(out, "log", logs.join("<br>"));
    if let Some((a, b)) = d.span_us {
        let wall = (b as f64 - a as f64) * 1e-6;
        row(
            out,
            "logged (UTC)",
            format!("{} to {} ({wall:.1} s)", utc(a), utc(b)),
        );
    }
    let c = d.counts;
    row(
        out,
        "frames",
        format!(
            "{} decoded, {} not decoded (outside the common dialect or a bad checksum), \
             {} bytes skipped",
            c.records, c.unparsed, c.skipped_bytes
        ),
    );
    row(
        out,
        "vehicle",
        d.vehicle.map_or(
            "no vehicle HEARTBEAT or position in the log".into(),
            |(s, c)| format!("system {s}, component {c}"),
        ),
    );
    if let (Some(a), Some(b)) = (d.position.first(), d.position.last()) {
        let what = if d.vehicle_time {
            "vehicle time"
        } else {
            "log time"
        };
        row(
            out,
            "positions",
            format!(
                "{} from {:.2} s to {:.2} s ({what})",
                d.position.len(),
                a[0],
                b[0]
            ),
        );
    }
    if let (Some(rows), Some(p)) = (i.truth, &i.opts.truth) {
        let span = rows
            .first()
            .zip(rows.last())
            .map_or(String::new(), |(a, b)| {
                format!(", {:.2} s to {:.2} s", a.t, b.t)
            });
        row(
            out,
            "truth",
            format!(
                "{} ({} rows{span})",
                esc(&p.display().to_string()),
                rows.len()
            ),
        );
    }
    let missions = d.missions.len();
    let mut plans: Vec<String> = i
        .plans
        .iter()
        .map(|p| {
            let drawn = p.points().len();
            let positional = p
                .items
                .iter()
                .filter(|it| it.kind().is_some_and(|c| c.has_position()))
                .count();
            let missing = if drawn < positional {
                format!(
                    ", {} not drawn (global frame and no origin)",
                    positional - drawn
                )
            } else {
                String::new()
            };
            format!(
                "{}: {} items, {drawn} positions drawn{missing}",
                esc(&p.name),
                p.items.len()
            )
        })
        .collect();
    if missions > 1 {
        plans.push(format!(
            "{missions} different missions transferred; the last is drawn"
        ));
    }
    if plans.is_empty() {
        plans.push("none (no mission transferred in the log, no --mission)".into());
    }
    row(out, "mission plan", plans.join("<br>"));
    out.push_str("</table>\n");
}

fn events(out: &mut String, d: &Dive) {
    out.push_str("<h2 id=\"events\">Events (STATUSTEXT)</h2>\n");
    if d.texts.is_empty() {
        out.push_str("<p>No status text in the log.</p>\n");
        return;
    }
    out.push_str(
        "<p class=\"note\">Numbered as the markers of the time charts, which show the \
         NOTICE and worse (red: WARNING and worse).</p>\n<table><tr><th>#</th><th>t (s)</th>\
         <th>UTC</th><th>severity</th><th>text</th></tr>\n",
    );
    for (k, t) in d.texts.iter().enumerate() {
        let sev = format!("{:?}", t.severity)
            .trim_start_matches("MAV_SEVERITY_")
            .to_string();
        let class = match (figures::marked(t.severity), sev.as_str()) {
            (false, _) => "",
            (true, "NOTICE") => " class=\"notice\"",
            (true, _) => " class=\"fault\"",
        };
        let _ = writeln!(
            out,
            "<tr{class}><td>{}</td><td>{:.2}</td><td>{}</td><td>{sev}</td><td>{}</td></tr>",
            k + 1,
            t.t,
            utc(t.unix_us),
            esc(&t.text)
        );
    }
    out.push_str("</table>\n");
}

fn modes(out: &mut String, d: &Dive) {
    out.push_str("<h2 id=\"modes\">Mode, arming and state (HEARTBEAT changes)</h2>\n");
    if d.modes.is_empty() {
        out.push_str("<p>No vehicle HEARTBEAT in the log.</p>\n");
        return;
    }
    out.push_str(
        "<table><tr><th>t (s)</th><th>UTC</th><th>mode</th><th>armed</th><th>state</th></tr>\n",
    );
    for m in &d.modes {
        let _ = writeln!(
            out,
            "<tr><td>{:.2}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            m.t,
            utc(m.unix_us),
            mode_name(m.mode),
            if m.armed { "armed" } else { "disarmed" },
            state_name(m.state)
        );
    }
    out.push_str("</table>\n");
}

fn plans(out: &mut String, plans: &[Plan]) {
    for p in plans {
        let _ = writeln!(out, "<h2>Mission plan: {}</h2>", esc(&p.name));
        out.push_str(
            "<table><tr><th>seq</th><th>command</th><th>frame</th><th>x north (m)</th>\
             <th>y east (m)</th><th>z depth (m)</th></tr>\n",
        );
        for (seq, it) in p.items.iter().enumerate() {
            let cmd = it
                .kind()
                .map_or(format!("MAV_CMD {}", it.command), |c| format!("{c:?}"));
            let pos = it
                .kind()
                .filter(|c| c.has_position())
                .and_then(|_| it.local_position(p.origin))
                .map_or("<td></td><td></td><td></td>".to_string(), |q| {
                    format!(
                        "<td>{:.2}</td><td>{:.2}</td><td>{:.2}</td>",
                        q[0], q[1], q[2]
                    )
                });
            let _ = writeln!(
                out,
                "<tr><td>{seq}</td><td>{cmd}</td><td>{}</td>{pos}</tr>",
                it.frame
            );
        }
        out.push_str("</table>\n");
    }
}

/// The page's HTML.
pub(crate) fn render(i: &Input) -> String {
    let title = i
        .opts
        .logs
        .first()
        .and_then(|p| p.file_name())
        .map_or("log".into(), |n| n.to_string_lossy().into_owned());
    let mut out = String::new();
    let _ = writeln!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>Dive report: {t}</title><style>{STYLE}</style></head><body>\n\
         <h1>Dive report: {t}</h1>",
        t = esc(&title)
    );
    summary(&mut out, i);
    let _ = writeln!(out, "<p class=\"note\">{}</p>", time_note(i));
    let captions = [
        "Track in plan view (x north up, y east right, same scale): the estimate, the \
         mission plan's waypoints numbered by sequence, the truth dashed.",
        "Depth: the reference, the estimate, the truth.",
        "Heading: the reference yaw, the estimate, the truth.",
        "Thruster commands, (SERVO_OUTPUT_RAW - 1500) / 400.",
        "Disturbance estimate: the FAESO's lumped disturbance as an earth-frame force; \
         with a truth CSV, the external disturbance tau_d dashed (the estimate also holds \
         the model's error).",
    ];
    for (f, c) in FILES.iter().zip(captions) {
        let _ = writeln!(
            out,
            "<figure><a href=\"{f}\"><img src=\"{f}\" alt=\"{f}\"></a><figcaption>{c}\
             </figcaption></figure>"
        );
    }
    events(&mut out, i.dive);
    modes(&mut out, i.dive);
    plans(&mut out, i.plans);
    out.push_str("</body></html>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_and_text_are_rendered_safely() {
        assert_eq!(utc(1_797_422_400_123_456), "2026-12-16 12:00:00.123");
        assert_eq!(utc(1_709_251_199_000_000), "2024-02-29 23:59:59.000");
        assert_eq!(
            esc("<b>\"a\" & b</b>"),
            "&lt;b&gt;&quot;a&quot; &amp; b&lt;/b&gt;"
        );
        assert_eq!(mode_name(2), "ALT_HOLD");
        assert_eq!(mode_name(42), "mode 42");
    }
}
