//! What an output directory holds besides its rows: `campaign.json` (the campaign's
//! definition and this directory's share of it), and the rows read back.

use serde::{Deserialize, Serialize};

/// Version of the output format.
pub const FORMAT: u32 = 1;

/// `campaign.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// [`FORMAT`].
    pub format: u32,
    /// Master seed.
    pub seed: u64,
    /// Cases of the whole campaign.
    pub cases: u64,
    /// Simulated seconds of every run.
    pub duration: f64,
    /// The schemes, in the controllers file's order (the rows' order within a case).
    pub schemes: Vec<String>,
    /// The scheme whose wins are counted.
    pub default: String,
    /// `K/N`; `1/1` for a whole campaign, run at once or merged.
    pub shard: String,
}

impl Meta {
    /// The JSON text written (pretty, one trailing newline).
    pub fn text(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("plain data");
        s.push('\n');
        s
    }

    /// The same campaign (everything but the shard).
    pub fn same_campaign(&self, o: &Meta) -> bool {
        Meta {
            shard: String::new(),
            ..self.clone()
        } == Meta {
            shard: String::new(),
            ..o.clone()
        }
    }

    /// Position of `scheme` in [`Meta::schemes`].
    pub fn scheme_index(&self, scheme: &str) -> Option<usize> {
        self.schemes.iter().position(|s| s == scheme)
    }
}

/// A row of `runs.jsonl` read back (what the summary and figures use: the printed
/// values, so a merged directory's summary is the unsharded one's).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Record {
    /// Case index.
    pub case: u64,
    /// Scheme.
    pub scheme: String,
    /// Scenario 1, 2, 3.
    pub scenario: u8,
    /// Frame name.
    pub frame: String,
    /// Noise decade.
    pub noise: String,
    /// `ok`, `diverged` or `refused`.
    pub status: String,
    /// Eq (40) from t = 0.
    pub rmset: Option<f64>,
    /// Eq (40) over t >= 10 s.
    pub rmset_10: Option<f64>,
    /// Eq (39).
    pub int: Option<f64>,
    /// Fraction of steps saturated.
    pub saturated: Option<f64>,
}

impl Record {
    /// Parses one line of `runs.jsonl`.
    pub fn parse(line: &str) -> Result<Record, serde_json::Error> {
        serde_json::from_str(line)
    }

    /// RMSET, +inf when refused (it loses every comparison and sorts last).
    pub fn rmset(&self) -> f64 {
        self.rmset.unwrap_or(f64::INFINITY)
    }

    /// RMSET over t >= 10 s, +inf when refused.
    pub fn rmset_10(&self) -> f64 {
        self.rmset_10.unwrap_or(f64::INFINITY)
    }

    /// INT, +inf when refused.
    pub fn int(&self) -> f64 {
        self.int.unwrap_or(f64::INFINITY)
    }
}
