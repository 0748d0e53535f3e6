//! Ctrl-C (SIGINT, SIGTERM with `ctrlc`'s defaults) as a flag that a
//! command-line loop polls, so it can leave its loop and `finish()` the log
//! instead of dying with an unindexed file.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use super::config::LogError;

static FLAG: Mutex<Option<Arc<AtomicBool>>> = Mutex::new(None);

/// Installs (once per process) a Ctrl-C handler that sets the returned
/// flag; later calls return the same flag. A second Ctrl-C while the flag
/// is already set exits the process at once (status 130): the log then
/// stays readable up to its last chunk.
pub fn install_interrupt_flag() -> Result<Arc<AtomicBool>, LogError> {
    let mut guard = FLAG.lock().map_err(|_| LogError::WriterPanicked)?;
    if let Some(flag) = guard.as_ref() {
        return Ok(Arc::clone(flag));
    }
    let flag = Arc::new(AtomicBool::new(false));
    let handler_flag = Arc::clone(&flag);
    ctrlc::set_handler(move || {
        if handler_flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    })
    .map_err(LogError::Interrupt)?;
    *guard = Some(Arc::clone(&flag));
    Ok(flag)
}
