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
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Plan(a) => cli::plan::run(&a),
        Command::Model(a) => cli::model::run(&a),
        Command::Gait(a) => cli::gait::run(&a),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}
