//! `rehab config`: the settings tree of a walk
//! ([`rehab_control::Settings`]): every setting with its default, doc and
//! unit as a TOML file to start from, the reference page
//! (`docs/settings.md`), or the check of a settings file.
use std::path::PathBuf;

use clap::Args;
use rehab_control::Settings;

#[derive(Args, Clone, Debug)]
pub struct ConfigArgs {
    /// Print every setting with its default, doc and unit as TOML (what
    /// `rehab walk --config` reads). The default when no other flag is
    /// given.
    #[arg(long, conflicts_with_all = ["markdown", "check"])]
    pub defaults: bool,
    /// Print the reference of every setting as Markdown (docs/settings.md).
    #[arg(long, conflicts_with = "check")]
    pub markdown: bool,
    /// Check a settings file and print the settings it changes, one
    /// `PATH = VALUE` a line.
    #[arg(long, value_name = "FILE")]
    pub check: Option<PathBuf>,
}

pub fn run(a: &ConfigArgs) -> Result<(), String> {
    if a.markdown {
        print!("{}", Settings::reference_markdown());
    } else if let Some(path) = &a.check {
        let s = Settings::load(path).map_err(|e| e.to_string())?;
        let changed = s.differences(&Settings::default());
        eprintln!(
            "{}: valid; {} of {} settings differ from the defaults",
            path.display(),
            changed.len(),
            Settings::reference().len()
        );
        for (path, value) in changed {
            println!("{path} = {value}");
        }
    } else {
        print!("{}", Settings::defaults_toml());
    }
    Ok(())
}
