//! Floats persisted exactly: finite values as JSON numbers (the shortest form that reads
//! back to the same `f32`), others (NaN, infinities, which JSON lacks) as their bit
//! pattern, e.g. `"0x7fc00000"`, so a restored mission is bit-identical to the upload.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Repr {
    Number(f32),
    Bits(String),
}

fn to_repr(v: f32) -> Repr {
    if v.is_finite() {
        Repr::Number(v)
    } else {
        Repr::Bits(format!("{:#010x}", v.to_bits()))
    }
}

fn from_repr<E: serde::de::Error>(r: Repr) -> Result<f32, E> {
    match r {
        Repr::Number(v) => Ok(v),
        Repr::Bits(s) => s
            .strip_prefix("0x")
            .and_then(|h| u32::from_str_radix(h, 16).ok())
            .map(f32::from_bits)
            .ok_or_else(|| E::custom(format!("{s:?} is not a float bit pattern (0x........)"))),
    }
}

pub mod float {
    use super::*;

    pub fn serialize<S: Serializer>(v: &f32, s: S) -> Result<S::Ok, S::Error> {
        to_repr(*v).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
        from_repr(Repr::deserialize(d)?)
    }
}

pub mod params {
    use super::*;

    pub fn serialize<S: Serializer>(v: &[f32; 4], s: S) -> Result<S::Ok, S::Error> {
        v.map(to_repr).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 4], D::Error> {
        let [a, b, c, e] = <[Repr; 4]>::deserialize(d)?;
        Ok([from_repr(a)?, from_repr(b)?, from_repr(c)?, from_repr(e)?])
    }
}
