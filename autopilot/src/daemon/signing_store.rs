//! The signing key and timestamps in the state directory.
//!
//! * `signing.key`: the 32-byte secret as 64 hexadecimal digits and a newline, mode
//!   0600. A key file that group or others may read is refused at start (as ssh
//!   refuses a private key), and so is one that does not parse: the daemon does not run
//!   with a key it cannot keep secret, nor silently without the key it was given.
//! * `signing.json`: [`Persisted`], the timestamps that refuse a replay after a restart.
//!
//! Both are written as every state file is (`persist::write_atomic`: temporary file,
//! fsync, rename, directory fsync).

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::persist;
use super::signing::Persisted;

/// File of the secret key.
pub fn key_file(dir: &Path) -> PathBuf {
    dir.join("signing.key")
}

/// File of the timestamps.
pub fn timestamps_file(dir: &Path) -> PathBuf {
    dir.join("signing.json")
}

/// MAVProxy's key of a passphrase (`signing setup PASSPHRASE`): its SHA-256.
pub fn key_of_passphrase(passphrase: &str) -> [u8; 32] {
    Sha256::digest(passphrase.as_bytes()).into()
}

/// The key in `dir`, if there is one.
pub fn load_key(dir: &Path) -> Result<Option<[u8; 32]>, String> {
    let path = key_file(dir);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .permissions()
            .mode();
        if mode & 0o077 != 0 {
            return Err(format!(
                "{} may be read by others (mode {:o}): `chmod 600 {}`",
                path.display(),
                mode & 0o777,
                path.display()
            ));
        }
    }
    parse_hex_key(text.trim())
        .map(Some)
        .ok_or_else(|| format!("{}: expected 64 hexadecimal digits", path.display()))
}

/// Writes the key (None: removes it, signing off), mode 0600.
pub fn save_key(dir: &Path, key: Option<&[u8; 32]>) -> std::io::Result<()> {
    let path = key_file(dir);
    match key {
        Some(k) => {
            let hex: String = k.iter().map(|b| format!("{b:02x}")).collect();
            persist::write_atomic_private(&path, format!("{hex}\n").as_bytes())
        }
        None => match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
            _ => persist::sync_dir(dir),
        },
    }
}

/// The saved timestamps (none saved: all zero, a clean start). A file that does not
/// parse is moved aside and reported; the daemon then refuses every frame stamped before
/// now, as after an unclean stop.
pub fn load_timestamps(dir: &Path) -> Result<Persisted, String> {
    Ok(
        persist::load_json(&timestamps_file(dir))?.unwrap_or(Persisted {
            clean: true,
            ..Default::default()
        }),
    )
}

/// Saves the timestamps.
pub fn save_timestamps(dir: &Path, p: &Persisted) -> std::io::Result<()> {
    let json = serde_json::to_string(p).map_err(std::io::Error::other)? + "\n";
    persist::write_atomic(&timestamps_file(dir), json.as_bytes())
}

/// A key from 64 hexadecimal digits (None: not that, or all zero).
pub fn parse_hex_key(s: &str) -> Option<[u8; 32]> {
    if s.len() != 64 || !s.is_ascii() {
        return None;
    }
    let mut key = [0u8; 32];
    for (i, k) in key.iter_mut().enumerate() {
        *k = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).ok()?;
    }
    // An all-zero key is SETUP_SIGNING's "signing off", never a key.
    key.iter().any(|b| *b != 0).then_some(key)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("signing-store-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn the_key_is_private_and_round_trips() {
        let d = dir("key");
        assert_eq!(load_key(&d), Ok(None));
        let k = key_of_passphrase("correct horse");
        save_key(&d, Some(&k)).unwrap();
        assert_eq!(load_key(&d), Ok(Some(k)));
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(key_file(&d))
                .unwrap()
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o600);
            std::fs::set_permissions(key_file(&d), std::fs::Permissions::from_mode(0o644)).unwrap();
            let e = load_key(&d).unwrap_err();
            assert!(e.contains("mode 644") && e.contains("chmod 600"), "{e}");
        }
        save_key(&d, None).unwrap();
        assert_eq!(load_key(&d), Ok(None));
        save_key(&d, None).unwrap();
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_key_file_that_does_not_parse_is_an_error() {
        let d = dir("bad");
        for text in ["abc\n", &"0".repeat(64), &"zz".repeat(32)] {
            persist::write_atomic_private(&key_file(&d), text.as_bytes()).unwrap();
            assert!(
                load_key(&d).unwrap_err().contains("64 hexadecimal"),
                "{text}"
            );
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    /// MAVProxy's `signing setup secret` sends SHA-256("secret").
    #[test]
    fn passphrases_hash_as_mavproxy_does() {
        let k = key_of_passphrase("abc");
        assert_eq!(
            k[..4],
            [0xba, 0x78, 0x16, 0xbf],
            "SHA-256(\"abc\") starts ba7816bf"
        );
    }

    #[test]
    fn timestamps_round_trip_and_default_to_a_clean_start() {
        let d = dir("ts");
        assert!(load_timestamps(&d).unwrap().clean);
        let p = Persisted {
            timestamp: 42,
            streams: vec![[1, 255, 190, 41]],
            clean: false,
        };
        save_timestamps(&d, &p).unwrap();
        assert_eq!(load_timestamps(&d).unwrap(), p);
        let _ = std::fs::remove_dir_all(&d);
    }
}
