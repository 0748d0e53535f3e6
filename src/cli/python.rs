//! Calling Python modules of the wheel (`python -m rehab.figures` for the
//! PNGs, `python -m rehab.campaign` for campaigns): the interpreter is
//! `$REHAB_PYTHON`, else `.venv/bin/python` of the working directory or of
//! the source tree, else `python3`; `python/` of the same tree is put on
//! `PYTHONPATH`. Without matplotlib the command to run is printed instead.
use std::path::{Path, PathBuf};
use std::process::Command;

fn roots() -> Vec<PathBuf> {
    let mut r = Vec::new();
    if let Ok(d) = std::env::current_dir() {
        r.push(d);
    }
    r.push(PathBuf::from(env!("CARGO_MANIFEST_DIR")));
    r
}

fn interpreter() -> (String, Option<PathBuf>) {
    let tree = roots()
        .into_iter()
        .find(|r| r.join("python/rehab/figures.py").is_file());
    if let Ok(p) = std::env::var("REHAB_PYTHON") {
        return (p, tree);
    }
    for r in roots() {
        let venv = r.join(".venv/bin/python");
        if venv.is_file() {
            return (venv.display().to_string(), tree);
        }
    }
    ("python3".to_string(), tree)
}

fn command(python: &str, tree: &Option<PathBuf>) -> Command {
    let mut c = Command::new(python);
    if let Some(t) = tree {
        let p = t.join("python");
        let old = std::env::var("PYTHONPATH").unwrap_or_default();
        c.env(
            "PYTHONPATH",
            if old.is_empty() {
                p.display().to_string()
            } else {
                format!("{}:{old}", p.display())
            },
        );
    }
    c
}

/// Runs `python -m rehab.figures ARGS`; `Ok(false)` (with the command
/// printed on stderr) when no interpreter with matplotlib is found.
pub fn figures(args: &[&str]) -> Result<bool, String> {
    let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
    match module("rehab.figures", "import matplotlib, rehab.figures", &args)? {
        None => {
            eprintln!("no python with matplotlib and rehab found (set REHAB_PYTHON); run: python -m rehab.figures {}", args.join(" "));
            Ok(false)
        }
        Some(0) => Ok(true),
        Some(code) => Err(format!(
            "python -m rehab.figures {} failed (exit status {code})",
            args.join(" ")
        )),
    }
}

/// Runs `python -m MODULE ARGS` with the first interpreter for which
/// `probe` (a Python statement) succeeds: its exit status, or `None` when
/// there is none.
///
/// # Errors
/// The interpreter cannot be started.
pub fn module(name: &str, probe: &str, args: &[String]) -> Result<Option<i32>, String> {
    let (python, tree) = interpreter();
    let usable = |tree: &Option<PathBuf>| {
        command(&python, tree)
            .args(["-c", probe])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    };
    // An installed wheel first: the source tree's `python/` has no
    // compiled `_rehab` unless `maturin develop` put one there, and on
    // PYTHONPATH it would shadow the wheel.
    let tree = if usable(&None) {
        None
    } else if usable(&tree) {
        tree
    } else {
        return Ok(None);
    };
    let status = command(&python, &tree)
        .args(["-m", name])
        .args(args)
        .status()
        .map_err(|e| format!("cannot run {python}: {e}"))?;
    // A signal (Ctrl-C) reads as the shell's 128 + 2.
    Ok(Some(status.code().unwrap_or(130)))
}

/// `path` as an argument.
pub fn arg(path: &Path) -> String {
    path.display().to_string()
}
