//! `rehab`: the command line of the project.
use clap::{Parser, Subcommand};

mod cli;

#[derive(Parser)]
#[command(
    name = "rehab",
    version,
    about = "Patient-driven walking on a self-balanced exoskeleton"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Replan one single-support step at 1 kHz while the target velocity drops.
    Plan(cli::plan::PlanArgs),
    /// Generate and check the nominal gait (one step at 1 kHz) and write it as CSV.
    Gait(cli::gait::GaitArgs),
    /// Write the URDF of the exoskeleton with a patient (height, mass).
    Model(cli::model::ModelArgs),
    /// Walk N steps with the controller on a plant (the reduced LIP plant or the full-body rapier one).
    Walk(cli::walk::WalkArgs),
    /// Re-run the controller on the logged sensors of a walk log and compare.
    Replay(cli::replay::ReplayArgs),
    /// The seed's stability map (Fig. 6): square waves of the target rate.
    Stability(cli::stability::StabilityArgs),
    /// Run the experiments and write docs/results.md with their figures.
    Results(cli::results::ResultsArgs),
    /// Run the executive against an in-process plant (the rapier full body).
    Exec(cli::exec::ExecArgs),
    /// The settings tree: every setting with its default, doc and unit (TOML or Markdown), or check a file.
    Config(cli::config::ConfigArgs),
    /// Campaigns: many walks over factors (patients, protocols, noise seeds, settings), locally or on Ray; `rehab campaign --help`.
    Campaign(cli::campaign::CampaignArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Plan(a) => cli::plan::run(&a),
        Command::Model(a) => cli::model::run(&a),
        Command::Gait(a) => cli::gait::run(&a),
        Command::Walk(a) => cli::walk::run(&a),
        Command::Replay(a) => cli::replay::run(&a),
        Command::Stability(a) => cli::stability::run(&a),
        Command::Results(a) => cli::results::run(&a),
        Command::Exec(a) => cli::exec::run(&a),
        Command::Config(a) => cli::config::run(&a),
        Command::Campaign(a) => cli::campaign::run(&a),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}
