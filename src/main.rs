//! The `mocaman` command line. Thin: each verb parses its arguments, calls the library, prints.

mod inspect;
mod output;
mod ros2_cmd;
mod run_cmd;
mod simulate_cmd;
mod tree_cmds;
mod verify_cmd;

use clap::{Parser, Subcommand, ValueEnum};
use output::Failed;
use std::path::PathBuf;
use std::process::ExitCode;

/// A number of seconds, finite and in (0, `max_s`].
fn seconds_up_to(text: &str, max_s: f64) -> Result<f64, String> {
    let v: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 && v <= max_s {
        Ok(v)
    } else {
        Err(format!("{text} s is not in (0, {max_s}] s"))
    }
}

/// A run's duration option (s): in (0, 86400].
fn run_seconds(text: &str) -> Result<f64, String> {
    seconds_up_to(text, 86_400.0)
}

/// A count option: a whole number, at least 1.
fn count(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        Ok(_) => Err("must be at least 1".into()),
        Err(_) => Err(format!("`{text}` is not a whole number")),
    }
}

/// mocaman: conjoined human-robot tasks for a mobile collaborative robot.
#[derive(Parser)]
#[command(name = "mocaman", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Where `mocaman run` runs the task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The built-in simulator.
    Sim,
    /// The robot, through ROS 2.
    Ros2,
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
    /// Check task files: parse, resolve every node, parameter, key and subtree, and report every
    /// error (file:line:col, the source line, a suggestion). Exit status 1 when any file has errors.
    Check {
        /// Task files (RON).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Another folder subtrees may be included from (besides the task's own folder and
        /// below); may be given several times.
        #[arg(long = "include-dir", value_name = "DIR")]
        include_dirs: Vec<PathBuf>,
    },
    /// Print the reference of every node: composites and decorators with their rules, and every
    /// leaf with its parameters (units, ranges, defaults), ports, outcomes, resources and halt bound.
    Nodes,
    /// Run a tree with scripted leaves and print the tick-by-tick trace.
    ///
    /// The script (RON): `Script(period_s: 0.1, ticks: 20, until_complete: false,
    /// leaves: {"tap": [Running, Success]}, default: Some([Success]))`. Each leaf returns its list one
    /// status per tick, then repeats the last; leaves not listed use `default`.
    Tick {
        /// The task file.
        file: PathBuf,
        /// The script.
        #[arg(long)]
        script: PathBuf,
        /// Print JSON (every node's status per tick, and halts) instead of text.
        #[arg(long)]
        json: bool,
        /// Another folder subtrees may be included from.
        #[arg(long = "include-dir", value_name = "DIR")]
        include_dirs: Vec<PathBuf>,
    },
    /// Run a task end to end, in the built-in simulator (the default) or on the robot through
    /// ROS 2 (`--backend ros2`), and print the summary.
    Run {
        /// The task file.
        task: PathBuf,
        /// Where the task runs: `sim` (the built-in simulator) or `ros2` (the robot's topics).
        #[arg(long, value_enum, default_value = "sim")]
        backend: Backend,
        /// The scenario (RON, `sim` only); default: `TASK.scenario.ron` next to the task.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// The ROS 2 configuration (RON, `ros2` only): topics, QoS, domain, joint names, gesture
        /// codes, watchdogs, the control trigger; default: the drivers' defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// End after this much robot time (s) if the tree has not completed (`ros2` only).
        #[arg(long, value_parser = run_seconds)]
        duration_s: Option<f64>,
        /// The recording folder (a rosbag2 bag); default `out/TASK-seedN/` (`out/TASK-ros2/`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Keep K_z at the preset's value when grasping (to see what the worker would feel).
        #[arg(long)]
        no_stiffness_raise: bool,
    },
    /// Re-run a recording's inputs (task, scenario, flags) through the same code and check that the
    /// new recording is byte-identical.
    Replay {
        /// A folder written by `mocaman run`.
        dir: PathBuf,
    },
    /// Verify tasks: the static checks, then the model checker over every environment event (any
    /// gesture, clamp change, force above the clamp capacity, FT dropout, hand completion, and
    /// every outcome each leaf's contract allows), running the engine's own tick and the
    /// supervisor's own step. Prints states explored, time, each property's verdict, and for each
    /// violated one a shortest counterexample, also written as a simulator scenario. Exit status 1
    /// when anything fails.
    Verify {
        /// Task files, or directories (their `*.ron` tasks, not scenarios or scripts).
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// Where counterexample scenarios are written.
        #[arg(long, default_value = "out/verify")]
        out: PathBuf,
        /// Stop exploring after this many states (the result is then not exhaustive).
        #[arg(long, default_value_t = 2_000_000, value_parser = count)]
        max_states: usize,
        /// Another folder subtrees may be included from.
        #[arg(long = "include-dir", value_name = "DIR")]
        include_dirs: Vec<PathBuf>,
        /// Fail (exit 1) on warnings of the static checks too; CI uses it on the shipped tasks.
        #[arg(long)]
        deny_warnings: bool,
        /// Also run N perturbed scenarios of each task in the simulator with its properties
        /// monitored; a violation is shrunk and written as a scenario (docs/verify.md §Properties).
        #[arg(long, value_name = "N", default_value_t = 0)]
        simulate: usize,
        /// The scenario `--simulate` perturbs (default: each task's `TASK.scenario.ron`).
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
        /// The seed of `--simulate`'s perturbations.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Export a tree to Graphviz DOT (`dot -Tsvg`) or BehaviorTree.CPP v4 XML (Groot2).
    Export {
        /// The task file.
        file: PathBuf,
        /// `dot` or `btcpp`.
        #[arg(long, default_value = "dot")]
        to: String,
        /// Another folder subtrees may be included from.
        #[arg(long = "include-dir", value_name = "DIR")]
        include_dirs: Vec<PathBuf>,
    },
}

fn dispatch(cli: Cli) -> Result<String, Failed> {
    Ok(match cli.command {
        Command::Inspect {
            urdf,
            config,
            state,
            frame,
        } => inspect::run(&urdf, config.as_deref(), &state, frame.as_deref())?,
        Command::Check {
            files,
            include_dirs,
        } => tree_cmds::check(&files, &include_dirs).map_err(Failed::Findings)?,
        Command::Verify {
            paths,
            out,
            max_states,
            include_dirs,
            deny_warnings,
            simulate,
            scenario,
            seed,
        } => verify_cmd::verify(
            &paths,
            &out,
            max_states,
            &include_dirs,
            deny_warnings,
            &verify_cmd::Simulate {
                runs: simulate,
                scenario,
                seed,
            },
        )
        .map_err(Failed::Findings)?,
        Command::Nodes => tree_cmds::nodes(),
        Command::Tick {
            file,
            script,
            json,
            include_dirs,
        } => tree_cmds::tick(&file, &script, json, &include_dirs)?,
        Command::Export {
            file,
            to,
            include_dirs,
        } => tree_cmds::export(&file, &to, &include_dirs)?,
        Command::Replay { dir } => run_cmd::replay(&dir)?,
        Command::Run {
            task,
            backend: Backend::Sim,
            scenario,
            config: None,
            duration_s: None,
            out,
            no_stiffness_raise,
        } => run_cmd::run(
            &task,
            scenario.as_deref(),
            out.as_deref(),
            no_stiffness_raise,
        )?,
        Command::Run {
            backend: Backend::Sim,
            ..
        } => {
            return Err("--config and --duration-s are for --backend ros2"
                .to_string()
                .into());
        }
        Command::Run {
            task,
            backend: Backend::Ros2,
            scenario: None,
            config,
            duration_s,
            out,
            no_stiffness_raise,
        } => ros2_cmd::run_ros2(
            &task,
            config.as_deref(),
            out.as_deref(),
            duration_s,
            no_stiffness_raise,
        )?,
        Command::Run {
            backend: Backend::Ros2,
            ..
        } => {
            return Err(
                "--scenario is for --backend sim: on the robot the world is real"
                    .to_string()
                    .into(),
            );
        }
    })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(text) => match output::stdout_line(&text) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                output::stderr_line(&format!("error: {e}"));
                ExitCode::from(2)
            }
        },
        Err(Failed::Findings(text)) => {
            if output::stderr_line(&text) {
                ExitCode::from(1)
            } else {
                ExitCode::from(2)
            }
        }
        Err(Failed::Error { report, message }) => {
            if let Some(r) = report
                && let Err(e) = output::stdout_line(&r)
            {
                output::stderr_line(&format!("error: {e}"));
            }
            output::stderr_line(&format!("error: {message}"));
            ExitCode::from(2)
        }
    }
}
