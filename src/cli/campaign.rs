//! `rehab campaign run SPEC --out DIR [--ray [ADDRESS]]` and `rehab
//! campaign report DIR`: the campaign engine of the Python package
//! (`python -m rehab.campaign`, which runs `rehab_walk`'s walks in-process
//! through the wheel, on this machine's cores or on Ray), called with the
//! same arguments. See docs/campaigns.md.
use clap::Args;

#[derive(Args, Clone, Debug)]
#[command(disable_help_flag = true)]
pub struct CampaignArgs {
    /// `run SPEC --out DIR [--ray [ADDRESS]] [--workers N] [--timeout S]
    /// [--retry]`, or `report DIR`; `--help` for the engine's own help.
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "ARGS"
    )]
    pub args: Vec<String>,
}

/// Runs the engine; exits with its status when it is not 0.
///
/// # Errors
/// No interpreter with the wheel, pyarrow and tqdm.
pub fn run(a: &CampaignArgs) -> Result<(), String> {
    let probe = "import pyarrow, tqdm, rehab._rehab, rehab.campaign";
    match super::python::module("rehab.campaign", probe, &a.args)? {
        None => Err(
            "no python with the rehab wheel, pyarrow and tqdm found: `pip install .[campaign]` in the source tree, or set REHAB_PYTHON"
                .into(),
        ),
        Some(0) => Ok(()),
        Some(code) => std::process::exit(code),
    }
}
