//! The state the daemon starts from: the persisted parameters and mission, and the
//! `--mission` file over them.

use tracing::{info, warn};

use super::Options;
use crate::daemon::core::Autopilot;
use crate::daemon::persist;

/// The persisted parameters (a file that cannot be read is reported and ignored).
pub(super) fn restore_params(ap: &mut Autopilot, opts: &Options) {
    match persist::load_params(&opts.state_dir) {
        Ok(values) => {
            let refused = ap.load_params(&values);
            if !values.is_empty() {
                info!(
                    "parameters restored from {} ({} values{})",
                    persist::params_file(&opts.state_dir).display(),
                    values.len(),
                    if refused.is_empty() {
                        String::new()
                    } else {
                        format!(", refused: {refused:?}")
                    }
                );
            }
        }
        Err(e) => warn!("persisted parameters not loaded: {e}"),
    }
}

/// The persisted mission, then the `--mission` file over it.
pub(super) fn restore_mission(ap: &mut Autopilot, opts: &Options) -> anyhow::Result<()> {
    match persist::load_mission(&opts.state_dir) {
        Ok(Some(stored)) => {
            let n = stored.mission.items.len();
            match ap.restore_mission(stored) {
                Ok(()) => info!(
                    "mission restored from {} ({n} items)",
                    persist::mission_file(&opts.state_dir).display()
                ),
                Err(e) => warn!("persisted mission not restored: {e}"),
            }
        }
        Ok(None) => {}
        Err(e) => warn!("persisted mission not loaded: {e}"),
    }
    if let Some(path) = &opts.mission {
        let loaded = mission::files::load(path)?;
        let n = loaded.items.len();
        ap.load_mission(loaded.items, loaded.home)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        info!("mission loaded from {} ({n} items)", path.display());
    }
    Ok(())
}
