//! `rehab plan`: the planner demo.
use clap::Args;

#[derive(Args)]
pub struct PlanArgs {}

pub fn run(_a: &PlanArgs) -> Result<(), String> {
    Ok(())
}
