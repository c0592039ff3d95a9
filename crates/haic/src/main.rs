//! `haic` — the one command line of the project.

use anyhow::{Context, Result};
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::path::PathBuf;

mod cmd_bench;
mod cmd_checkpoint;
mod cmd_deploy;
mod cmd_eval;
mod cmd_motion;
mod cmd_motion_import;
mod cmd_report;
mod cmd_stand;
mod cmd_sweep;
mod cmd_task;
mod cmd_train;
mod gmr_python;

#[derive(Parser)]
#[command(
    name = "haic",
    version,
    about = "HAIC: dynamics-aware whole-body control of a Unitree G1 (MuJoCo, PPO, deploy)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Hold the default pose under the paper's PD gains on flat ground and report what happens.
    Stand {
        /// Simulated seconds.
        #[arg(long, default_value_t = 5.0)]
        seconds: f64,
        /// Output folder for `stand.csv` (per control step: time, pelvis height, foot forces).
        #[arg(long, default_value = "runs/stand")]
        out: PathBuf,
        /// Print a JSON summary instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Reference motion clips.
    Motion {
        #[command(subcommand)]
        what: cmd_motion::MotionWhat,
    },
    /// The paper's tasks.
    Task {
        #[command(subcommand)]
        what: cmd_task::TaskWhat,
    },
    /// Train a policy with PPO (the privileged teacher).
    Train(Box<cmd_train::TrainArgs>),
    /// Evaluate a checkpoint: success rate and the paper's metrics.
    Eval(cmd_train::EvalArgs),
    /// Render a rollout of a checkpoint as a video, with the reference motion as a ghost.
    Render(cmd_eval::RenderArgs),
    /// Evaluate under one perturbation at a time (the paper's robustness study): CSV + PNG; or
    /// (`--leave-one-out`) the table protocol with one group of its randomization held at a time.
    Robustness(cmd_eval::RobustnessArgs),
    /// Tables (the paper's simulation table, an ablation) and learning curves of training runs;
    /// each run's latest checkpoint is evaluated once and cached in `RUN/eval/`.
    Report(cmd_report::ReportArgs),
    /// Checkpoints as files: a compact copy (no optimizer or env state) to ship or commit.
    Checkpoint {
        #[command(subcommand)]
        what: cmd_checkpoint::CheckpointWhat,
    },
    /// Export a checkpoint: policy.onnx + policy.json + policy.haic (runtime artifact).
    Export(cmd_deploy::ExportArgs),
    /// Run a policy artifact on the G1 (or the sim bridge) over DDS, through the safety FSM.
    Deploy(cmd_deploy::DeployArgs),
    /// The MuJoCo G1 behind the rt/lowcmd / rt/lowstate DDS topics, in real time.
    SimBridge(cmd_deploy::SimBridgeArgs),
    /// Sim2sim: a policy artifact through the deploy stack against the bridge's physics, next to
    /// the same artifact in the training simulator.
    Sim2sim(cmd_eval::Sim2SimArgs),
    /// A grid of training runs from a plan (tasks × stages × variants × seeds) on Slurm or on
    /// this machine; `haic sweep status DIR` shows each run's state and progress.
    Sweep(Box<cmd_sweep::SweepArgs>),
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: cmd_bench::BenchWhat,
    },
}

fn main() -> Result<()> {
    // The matches are kept: `haic train --resume` tells a flag given on the command line from
    // a default (`ArgMatches::value_source`).
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    match cli.command {
        Command::Stand { seconds, out, json } => {
            cmd_stand::run(seconds, &out, json).context("haic stand")
        }
        Command::Bench { what } => cmd_bench::run(what),
        Command::Task { what } => cmd_task::run(what),
        Command::Train(a) => {
            let given = matches
                .subcommand_matches("train")
                .map(cmd_train::given_flags)
                .unwrap_or_default();
            cmd_train::run_train(*a, &given)
        }
        Command::Eval(a) => cmd_train::run_eval(a),
        Command::Render(a) => cmd_eval::run_render(a),
        Command::Robustness(a) => cmd_eval::run_robustness(a),
        Command::Report(a) => cmd_report::run_report(a),
        Command::Checkpoint { what } => cmd_checkpoint::run(what),
        Command::Export(a) => cmd_deploy::run_export(a),
        Command::Deploy(a) => cmd_deploy::run_deploy(a),
        Command::SimBridge(a) => cmd_deploy::run_sim_bridge(a),
        Command::Sim2sim(a) => cmd_eval::run_sim2sim(a),
        Command::Sweep(a) => cmd_sweep::run(*a),
        Command::Motion { what } => {
            if !cmd_motion::run(what)? {
                std::process::exit(1);
            }
            Ok(())
        }
    }
}
