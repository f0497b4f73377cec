//! What the diagnostic examples share.

use control::fdi::Diagnosis;

/// Prints one declaration on a line: kind, thrusters, effectiveness, when, its onset
/// and the statistic it rests on.
pub fn print_declaration(d: &Diagnosis) {
    println!(
        "  {:?} {}: {:.2} at {:.2} s (onset {:.2} s, S {:.1})",
        d.kind,
        control::fdi::names(d.thrusters),
        d.effectiveness,
        d.at,
        d.onset,
        d.statistic
    );
}
