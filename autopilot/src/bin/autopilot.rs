//! `autopilot`: the AUV autopilot daemon.
//!
//! `autopilot` flies against the plant named in the configuration (plant-sim on TCP
//! 4560 by default); `autopilot sim` also starts the built-in simulated plant (paced at
//! real time) so that a ground station can connect at once; `autopilot check-config
//! FILE` validates a configuration. Both run from any directory on the configuration
//! embedded in the binary (a copy of `config/` at build time); `--config FILE` reads a
//! file instead. `autopilot report LOG` draws the dive report of a telemetry log
//! (the `report` crate; docs/logs.md).

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use autopilot::daemon::run::{self, Options};
use autopilot::daemon::{AutopilotConfig, DaemonConfig, embedded, persist};

/// AUV autopilot: FAESO + FADSC over MAVLink 2.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Configuration file [default: the configuration embedded in the binary, a copy
    /// of config/autopilot.toml and the files it names at build time].
    #[arg(long, global = true)]
    config: Option<PathBuf>,
    /// Plant link (overrides the configuration), e.g. tcpout:127.0.0.1:4560.
    #[arg(long, global = true)]
    plant: Option<String>,
    /// Ground-station link (repeatable; overrides the configuration), e.g.
    /// udpout:127.0.0.1:14550, tcpin:127.0.0.1:5760, udpin:0.0.0.0:14551; options after
    /// commas: convention=px4 (PX4's mode, parameter and mission numbering, for
    /// MAVSDK), signing=require|sign|off, trusted=yes (SETUP_SIGNING taken over it).
    #[arg(long = "gcs", global = true)]
    gcs: Vec<String>,
    /// Directory of persisted state (parameters, mission).
    #[arg(long, global = true)]
    state_dir: Option<PathBuf>,
    /// Write the control-loop statistics (jitter, latency) as JSON here at exit.
    #[arg(long, global = true)]
    stats: Option<PathBuf>,
    /// Preload a mission (QGC WPL 110 `.waypoints` or QGroundControl `.plan`),
    /// replacing the stored one; a `.plan`'s planned home becomes the origin. With
    /// `report`: a mission plan to draw on the track.
    #[arg(long, global = true)]
    mission: Option<PathBuf>,
    #[command(subcommand)]
    command: Option<Cmd>,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Validate a configuration file and print every problem with its field.
    CheckConfig {
        /// The file.
        file: PathBuf,
    },
    /// Run with the built-in simulated plant (plant-sim in this process, over loopback
    /// TCP, lockstep paced at `--speed` times real time).
    Sim {
        /// Scenario of the simulated plant [default: the embedded copy of
        /// config/scenarios/dive.toml].
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Pacing (1 = real time).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Write the simulated plant's ground truth (CSV, plant-sim's columns) here.
        #[arg(long)]
        truth: Option<PathBuf>,
    },
    /// Write the MAVLink 2 signing key into the state directory (`signing.key`, mode
    /// 0600) as MAVProxy derives it from a passphrase (`signing setup PASSPHRASE`: its
    /// SHA-256); the daemon reads it at its next start.
    SigningKey {
        /// The passphrase (it shows in the process list: prefer --passphrase-file).
        #[arg(long, conflicts_with_all = ["passphrase_file", "key_hex", "remove"])]
        passphrase: Option<String>,
        /// A file whose first line is the passphrase (`-`: standard input).
        #[arg(long, conflicts_with_all = ["key_hex", "remove"])]
        passphrase_file: Option<PathBuf>,
        /// The 32-byte key itself, as 64 hexadecimal digits (from a tool that shows its
        /// key rather than a passphrase).
        #[arg(long, conflicts_with = "remove")]
        key_hex: Option<String>,
        /// Remove the key: signing is off at the next start.
        #[arg(long)]
        remove: bool,
    },
    /// Write the dive report of a telemetry log (.tlog): SVG figures and index.html,
    /// whose path is printed.
    Report {
        /// The log; several are read in order as one (the files of a rotated run).
        #[arg(required = true)]
        logs: Vec<PathBuf>,
        /// plant-sim's ground-truth CSV of the same run (`sim --truth`, `plant-sim
        /// --truth`), drawn against the estimate.
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Output directory [default: the first log's path with `.report` for `.tlog`].
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        // Colours only on a terminal: a log file or a pipe gets plain text.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    match real_main(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("autopilot: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn real_main(cli: Cli) -> Result<()> {
    if let Some(Cmd::CheckConfig { file }) = &cli.command {
        return match AutopilotConfig::load(file) {
            Ok(_) => {
                println!("{}: ok", file.display());
                Ok(())
            }
            Err(e) => {
                println!("{e}");
                anyhow::bail!("{} is not valid", file.display())
            }
        };
    }
    if let Some(Cmd::SigningKey {
        passphrase,
        passphrase_file,
        key_hex,
        remove,
    }) = &cli.command
    {
        return signing_key(&cli, passphrase, passphrase_file, key_hex, *remove);
    }
    let cfg = match &cli.config {
        Some(file) => AutopilotConfig::load(file)?,
        None => embedded::config()?,
    };
    if let Some(Cmd::Report { logs, truth, out }) = &cli.command {
        return write_report(&cli, &cfg, logs, truth, out);
    }
    let mut opts = Options {
        plant: cli
            .plant
            .clone()
            .unwrap_or_else(|| cfg.file.links.plant.clone()),
        gcs: if cli.gcs.is_empty() {
            cfg.file.links.gcs.clone()
        } else {
            cli.gcs.clone()
        },
        state_dir: cli
            .state_dir
            .clone()
            .unwrap_or_else(persist::default_state_dir),
        stats: cli.stats.clone(),
        mission: cli.mission.clone(),
    };
    let stop_plant = Arc::new(AtomicBool::new(false));
    let mut plant_thread = None;
    if let Some(Cmd::Sim {
        scenario,
        speed,
        truth,
    }) = &cli.command
    {
        let scenario = match scenario {
            Some(file) => plant_sim::Scenario::load(file)?,
            None => embedded::scenario()?,
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let stop = stop_plant.clone();
        let speed = *speed;
        let truth = truth.clone();
        plant_thread = Some(std::thread::spawn(move || {
            let opts = plant_sim::server::Options {
                link: "tcpin:127.0.0.1:0".parse().expect("literal"),
                mode: plant_sim::session::Mode::Lockstep { speed: Some(speed) },
                seed: scenario.noise.seed,
                truth,
                summary: None,
                system_id: 1,
                component_id: 197,
                spin: std::time::Duration::ZERO,
                command: None,
            };
            plant_sim::server::run(&scenario, &opts, &stop, &mut |a| {
                let _ = tx.send(a);
            })
        }));
        let addr = rx.recv().context("the simulated plant did not start")?;
        println!("plant-sim listening on {addr}");
        opts.plant = format!("tcpout:{addr}");
    }
    // One thread: the event loop waits in epoll itself and runs the core task when a
    // measurement arrives (a multi-thread runtime hands each wake-up from its I/O driver
    // to a parked worker, two thread wake-ups per measurement instead of one).
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let report = runtime.block_on(async {
        let (ready_tx, mut ready_rx) = tokio::sync::mpsc::unbounded_channel();
        tokio::spawn(async move {
            while let Some(line) = ready_rx.recv().await {
                println!("listening on {line}");
                let _ = std::io::stdout().flush();
            }
        });
        run::run(cfg, opts, shutdown(), ready_tx).await
    });
    stop_plant.store(true, Ordering::Relaxed);
    if let Some(t) = plant_thread {
        let _ = t.join();
    }
    report.map(|_| ())
}

/// `autopilot signing-key`.
fn signing_key(
    cli: &Cli,
    passphrase: &Option<String>,
    file: &Option<PathBuf>,
    key_hex: &Option<String>,
    remove: bool,
) -> Result<()> {
    use autopilot::daemon::signing_store;
    let dir = cli
        .state_dir
        .clone()
        .unwrap_or_else(persist::default_state_dir);
    std::fs::create_dir_all(&dir).with_context(|| dir.display().to_string())?;
    if remove {
        signing_store::save_key(&dir, None)?;
        println!("{}: removed", signing_store::key_file(&dir).display());
        return Ok(());
    }
    if let Some(hex) = key_hex {
        let key = signing_store::parse_hex_key(hex.trim())
            .context("--key-hex: expected 64 hexadecimal digits, not all zero")?;
        signing_store::save_key(&dir, Some(&key))?;
        println!(
            "{}: written (mode 0600)",
            signing_store::key_file(&dir).display()
        );
        return Ok(());
    }
    let phrase = match (passphrase, file) {
        (Some(p), _) => p.clone(),
        (None, Some(f)) => {
            let text = if f.as_os_str() == "-" {
                std::io::read_to_string(std::io::stdin())?
            } else {
                std::fs::read_to_string(f).with_context(|| f.display().to_string())?
            };
            text.lines().next().unwrap_or("").to_string()
        }
        (None, None) => {
            anyhow::bail!("give --passphrase, --passphrase-file, --key-hex or --remove")
        }
    };
    if phrase.is_empty() {
        anyhow::bail!("the passphrase is empty");
    }
    let key = signing_store::key_of_passphrase(&phrase);
    signing_store::save_key(&dir, Some(&key))?;
    println!(
        "{}: written (mode 0600)",
        signing_store::key_file(&dir).display()
    );
    Ok(())
}

/// `autopilot report`: global-frame mission items are placed about the log's
/// GPS_GLOBAL_ORIGIN, else a `.plan`'s home, else the configuration's `[mission] origin`.
fn write_report(
    cli: &Cli,
    cfg: &DaemonConfig,
    logs: &[PathBuf],
    truth: &Option<PathBuf>,
    out: &Option<PathBuf>,
) -> Result<()> {
    let opts = report::dive::Options {
        logs: logs.to_vec(),
        truth: truth.clone(),
        mission: cli.mission.clone(),
        out: out
            .clone()
            .unwrap_or_else(|| report::dive::default_out(&logs[0])),
        origin: cfg
            .file
            .mission
            .origin
            .map(|[lat, lon]| mission::Origin { lat, lon }),
    };
    let written = report::dive::write(&opts)?;
    let c = written.counts;
    tracing::info!(
        records = c.records,
        not_decoded = c.unparsed,
        skipped_bytes = c.skipped_bytes,
        "report written"
    );
    println!("{}", written.index.display());
    Ok(())
}

async fn shutdown() {
    #[cfg(unix)]
    {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
            .expect("SIGTERM handler");
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    let _ = tokio::signal::ctrl_c().await;
}
