//! The `mocaman` command line. Thin: each verb parses its arguments, calls the library, prints.

mod inspect;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// mocaman: conjoined human-robot tasks for a mobile collaborative robot.
#[derive(Parser)]
#[command(name = "mocaman", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a robot model's joint order and its dynamics at one state, as JSON.
    ///
    /// Output keys: joint_names, mass_matrix (rows), rnea, gravity, nonlinear_effects, aba, and frame
    /// {name, translation, rotation (world_from_frame, rows), jacobian (6 rows: linear then angular,
    /// world-aligned axes, at the frame origin), jdot_qd}.
    Inspect {
        /// The URDF file.
        #[arg(long)]
        urdf: PathBuf,
        /// A robot configuration (RON) that adds the mobile base and sets gravity; without it the
        /// URDF's root link is fixed in the world.
        #[arg(long)]
        config: Option<PathBuf>,
        /// JSON with arrays `q`, `qd`, `qdd` (and optionally `tau`, default zero, the input of aba)
        /// in the model's joint order. Run with `--state -` to read standard input.
        #[arg(long)]
        state: PathBuf,
        /// The frame to report; default: the configuration's end effector, else the last link.
        #[arg(long)]
        frame: Option<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect {
            urdf,
            config,
            state,
            frame,
        } => inspect::run(&urdf, config.as_deref(), &state, frame.as_deref()),
    };
    match result {
        Ok(text) => {
            println!("{text}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
    }
}
