//! A ground-station link as configured (`[links] gcs`, `--gcs`): a rust-mavlink
//! address, then options after commas, `tcpin:127.0.0.1:5761,convention=px4`. The
//! address is the part before the first comma (no address form has one).
//!
//! Options:
//! * `convention=ardusub|px4`: how the link numbers modes, integer parameters and
//!   mission items ([`Convention`]); ArduSub's by default.
//! * `signing=require|sign|off`: MAVLink 2 signing on this link once the vehicle has a
//!   key ([`Policy`]); `require` by default.
//! * `trusted=yes|no`: whether SETUP_SIGNING (a new key) is taken over this link; only
//!   a link nobody else can reach (a USB cable, a serial line on the vehicle) should be;
//!   `no` by default.

use std::fmt;
use std::str::FromStr;

use link::Address;

use super::signing::Policy;
use super::wire::Convention;

/// How a link speaks, from the options after its address.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkOptions {
    /// Its convention.
    pub convention: Convention,
    /// Its signing policy.
    pub signing: Policy,
    /// SETUP_SIGNING is taken over it.
    pub trusted: bool,
}

/// A configured ground-station link.
#[derive(Debug, Clone, PartialEq)]
pub struct GcsLink {
    /// Where.
    pub address: Address,
    /// How.
    pub options: LinkOptions,
}

impl FromStr for GcsLink {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let mut parts = s.split(',');
        let address = parts.next().unwrap_or("").parse::<Address>()?;
        let mut options = LinkOptions::default();
        for opt in parts {
            let Some((key, value)) = opt.split_once('=') else {
                return Err(format!(
                    "option {opt:?}: expected KEY=VALUE, e.g. convention=px4"
                ));
            };
            match key {
                "convention" => options.convention = value.parse()?,
                "signing" => options.signing = value.parse()?,
                "trusted" => {
                    options.trusted = match value {
                        "yes" => true,
                        "no" => false,
                        _ => return Err(format!("trusted={value:?}: expected yes or no")),
                    }
                }
                _ => {
                    return Err(format!(
                        "unknown link option {key:?}: expected convention, signing or trusted"
                    ));
                }
            }
        }
        Ok(GcsLink { address, options })
    }
}

impl fmt::Display for LinkOptions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "convention {}, signing {}{}",
            self.convention.name(),
            self.signing.name(),
            if self.trusted { ", trusted" } else { "" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn address_then_options() {
        let l: GcsLink = "tcpin:127.0.0.1:5761,convention=px4".parse().unwrap();
        assert_eq!(l.address, "tcpin:127.0.0.1:5761".parse().unwrap());
        assert_eq!(l.options.convention, Convention::Px4);
        let l: GcsLink = "udpin:0.0.0.0:14550".parse().unwrap();
        assert_eq!(l.options, LinkOptions::default());
        let l: GcsLink = "serial:/dev/ttyUSB0:57600,convention=ardusub"
            .parse()
            .unwrap();
        assert_eq!(l.options.convention, Convention::ArduSub);
        let l: GcsLink = "serial:/dev/ttyACM0:115200,trusted=yes,signing=sign"
            .parse()
            .unwrap();
        assert!(l.options.trusted);
        assert_eq!(l.options.signing, Policy::Sign);
        assert_eq!(LinkOptions::default().signing, Policy::Require);
        assert!(!LinkOptions::default().trusted);
    }

    #[test]
    fn bad_options_say_what_was_expected() {
        let e = |s: &str| s.parse::<GcsLink>().unwrap_err();
        assert!(e("tcpin:127.0.0.1:1,convention=px5").contains("expected ardusub or px4"));
        assert!(e("tcpin:127.0.0.1:1,signing").contains("expected KEY=VALUE"));
        assert!(e("tcpin:127.0.0.1:1,speed=2").contains("unknown link option \"speed\""));
        assert!(e("tcpin:127.0.0.1:1,signing=on").contains("off, sign or require"));
        assert!(e("tcpin:127.0.0.1:1,trusted=1").contains("expected yes or no"));
        assert!(e("tcpin:127.0.0.1,convention=px4").contains("port"));
    }
}
