//! The command line of `lsc` (clap): its subcommands and their arguments. Values of control commands are taken as text and checked by
//! [`crate::params`], so every bad value gets the same message: the argument, the value, what is
//! allowed.

use clap::{Args, Parser, Subcommand, ValueEnum};
use lsc_tui::view_options::ViewOptions;
use std::path::PathBuf;

/// lsc — terminal client of the LSC simulation daemon (lscd).
#[derive(Debug, Parser)]
#[command(name = "lsc", version, about, long_about = None)]
pub struct Cli {
    /// What to do (without one: attach to the only running daemon, or choose one).
    #[command(subcommand)]
    pub command: Option<CliCommand>,
    /// Options of the interactive views.
    #[command(flatten)]
    pub view: ViewOptions,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum CliCommand {
    /// Attach to daemon NAME (q detaches; the daemon keeps running).
    Attach {
        /// Daemon name (see `lsc list`).
        name: String,
        /// Options of the views.
        #[command(flatten)]
        view: ViewOptions,
    },
    /// Replay a recording (`lscd run --record FILE.mcap`) with the same views.
    Replay {
        /// The recording.
        file: PathBuf,
        /// Playback speed to start with (0.25, 0.5, 1, 2, 4, 8 or 16; +/- change it).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Options of the views.
        #[command(flatten)]
        view: ViewOptions,
    },
    /// Start the demo daemon in the background unless it runs, then attach to it.
    Demo {
        /// Daemon name (another one keeps two users' demos apart).
        #[arg(long, default_value = crate::commands::demo::DEMO_NAME)]
        name: String,
        /// Options of the views.
        #[command(flatten)]
        view: ViewOptions,
    },
    /// List the running daemons: state, simulated time of the end, percent done, steps/s,
    /// ETA, uptime.
    List {
        /// One JSON array instead of lines.
        #[arg(long)]
        json: bool,
    },
    /// Control daemon NAME: status, pause, resume, step K, set ..., checkpoint, stop.
    Ctl(CtlArgs),
    /// Export a recording for other tools: `--vtk DIR` writes VTK XML files for ParaView (a
    /// .vtp of the subspheres per particle snapshot, a .vtr of the y–z fields per field frame,
    /// particles.pvd and fields.pvd with the simulated times).
    Export {
        /// The recording (`lscd run --record FILE.mcap`).
        file: PathBuf,
        /// Directory to write the VTK files into (created if missing; files in it of the same
        /// names are replaced).
        #[arg(long, value_name = "DIR")]
        vtk: PathBuf,
    },
}

/// `lsc ctl NAME COMMAND`.
#[derive(Debug, Args)]
pub struct CtlArgs {
    /// Daemon name (see `lsc list`).
    pub name: String,
    /// The request.
    #[command(subcommand)]
    pub command: CtlCommand,
    /// Print the reply (or the status) as JSON.
    #[arg(long, global = true)]
    pub json: bool,
    /// Seconds to wait for the daemon's answer before giving up (exit 3).
    #[arg(long, global = true, default_value_t = 5.0, value_name = "S")]
    pub timeout: f64,
}

/// A control request on the command line.
#[derive(Debug, Clone, PartialEq, Subcommand)]
pub enum CtlCommand {
    /// Print the daemon's last status.
    Status,
    /// Pause after the current step.
    Pause,
    /// Resume stepping.
    Resume,
    /// While paused: take K steps, then stay paused.
    Step {
        /// Steps (1 to 10000000).
        count: String,
    },
    /// Change a parameter of the run.
    Set {
        /// Which one.
        #[command(subcommand)]
        what: SetCommand,
    },
    /// Write a checkpoint now (while halted by the guard: to NAME.tripped.checkpoint.json,
    /// keeping the last good one).
    Checkpoint,
    /// Go back to the last good checkpoint (the way out of a guard trip): the state, schedule
    /// and averages of that file, with the wall velocity and end time now in force.
    Rewind,
    /// Finish the step, close the recording, write a checkpoint and exit.
    Stop,
}

/// `lsc ctl NAME set ...`.
#[derive(Debug, Clone, PartialEq, Subcommand)]
pub enum SetCommand {
    /// Shear velocity V of the cell, m/s (walls at ∓V/2).
    WallVelocity {
        /// m/s.
        #[arg(allow_hyphen_values = true)]
        value: String,
    },
    /// Simulated end time, s.
    EndTime {
        /// s.
        #[arg(allow_hyphen_values = true)]
        value: String,
    },
    /// Restart the running averages from this simulated time, s.
    AveragingFrom {
        /// s.
        #[arg(allow_hyphen_values = true)]
        value: String,
    },
    /// Simulated seconds between periodic checkpoints (0: none).
    CheckpointEvery {
        /// s.
        #[arg(allow_hyphen_values = true)]
        value: String,
    },
    /// Publications per second of one stream.
    PublishRate {
        /// The stream.
        stream: RateStream,
        /// Hz.
        #[arg(allow_hyphen_values = true)]
        value: String,
    },
    /// Particle snapshots recorded per second (0: none).
    RecordParticlesRate {
        /// Hz.
        #[arg(allow_hyphen_values = true)]
        value: String,
    },
    /// Field frames recorded per second (0: none).
    RecordFieldsRate {
        /// Hz.
        #[arg(allow_hyphen_values = true)]
        value: String,
    },
}

/// A stream whose publish rate can be set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RateStream {
    /// Status frames.
    Status,
    /// Field averages.
    Fields,
    /// Particle positions.
    Particles,
}

impl RateStream {
    /// The protocol's stream.
    pub fn stream(self) -> lsc_shared::protocol::Stream {
        use lsc_shared::protocol::Stream;
        match self {
            Self::Status => Stream::Status,
            Self::Fields => Stream::Fields,
            Self::Particles => Stream::Particles,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_tui::view_options::DEFAULT_FPS;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("lsc").chain(args.iter().copied()))
    }

    #[test]
    fn control_commands_parse_with_negative_values_and_trailing_flags() {
        let cli = parse(&["ctl", "demo", "set", "wall-velocity", "-0.05", "--json"])
            .unwrap_or_else(|e| panic!("{e}"));
        let Some(CliCommand::Ctl(ctl)) = cli.command else {
            panic!("ctl")
        };
        assert!(ctl.json);
        assert_eq!(
            ctl.command,
            CtlCommand::Set {
                what: SetCommand::WallVelocity {
                    value: "-0.05".into()
                }
            }
        );
        let cli = parse(&["ctl", "d", "set", "publish-rate", "fields", "2"])
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(cli.command, Some(CliCommand::Ctl(_))));
        let e = parse(&["ctl", "d", "set", "publish-rate", "events", "2"]).expect_err("events");
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("events"), "{e}");
        let e = parse(&["ctl", "d", "jump"]).expect_err("unknown");
        assert_eq!(e.exit_code(), 2);
        let cli = parse(&["ctl", "d", "rewind"]).unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(cli.command, Some(CliCommand::Ctl(c)) if c.command == CtlCommand::Rewind));
    }

    #[test]
    fn export_takes_a_recording_and_a_vtk_directory() {
        let cli = parse(&["export", "run.mcap", "--vtk", "out"]).unwrap_or_else(|e| panic!("{e}"));
        let Some(CliCommand::Export { file, vtk }) = cli.command else {
            panic!("export")
        };
        assert_eq!(
            (file, vtk),
            (PathBuf::from("run.mcap"), PathBuf::from("out"))
        );
        let e = parse(&["export", "run.mcap"]).expect_err("no --vtk");
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("--vtk"), "{e}");
    }

    #[test]
    fn fps_is_capped() {
        let cli = parse(&["--fps", "30", "demo"]).unwrap_or_else(|e| panic!("{e}"));
        let e = cli.view.check().expect_err("30 fps");
        assert!(e.contains("--fps = 30") && e.contains("0.5 to 10"), "{e}");
        let cli = parse(&["replay", "x.mcap", "--fps", "2"]).unwrap_or_else(|e| panic!("{e}"));
        let Some(CliCommand::Replay { view, .. }) = cli.command else {
            panic!("replay")
        };
        assert_eq!(view.or(&cli.view).fps(), 2.0);
        assert_eq!(view.check(), Ok(()));
    }

    #[test]
    fn view_options_are_not_options_of_ctl_and_list() {
        // The issue: `lsc ctl --help` listed --fps and --mono, which mean nothing there.
        for args in [
            &["ctl", "demo", "status", "--fps", "2"][..],
            &["ctl", "demo", "status", "--mono"],
            &["list", "--quiet"],
        ] {
            let e = parse(args).expect_err("a view option of ctl or list");
            assert_eq!(e.exit_code(), 2, "{args:?}");
        }
        let mut help = Vec::new();
        let mut cmd = <Cli as clap::CommandFactory>::command();
        let ctl = cmd.find_subcommand_mut("ctl").expect("ctl");
        ctl.write_long_help(&mut help).expect("help");
        let help = String::from_utf8_lossy(&help);
        assert!(
            !help.contains("--fps") && !help.contains("--mono"),
            "{help}"
        );
        let cli = parse(&["--mono", "demo", "--quiet"]).unwrap_or_else(|e| panic!("{e}"));
        let Some(CliCommand::Demo { view, .. }) = cli.command else {
            panic!("demo")
        };
        let view = view.or(&cli.view);
        assert!(view.mono && view.quiet && view.fps() == DEFAULT_FPS);
    }
}
