//! The diagnostics' recorder of controller inputs (`record_inputs`, `take_recorded_inputs`), apart
//! from `diagnostics.rs` so that the controller's `step` can feed it without an import cycle.

use crate::command::{Command, ControlInput};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

static RECORDING: AtomicBool = AtomicBool::new(false);
static RECORDED: Mutex<Vec<(ControlInput, Command)>> = Mutex::new(Vec::new());

/// Record the input of every step of every controller from now on (allocates), or stop.
pub fn record_inputs(on: bool) {
    RECORDING.store(on, Ordering::SeqCst);
}

/// The inputs recorded since the last call and the commands they gave, in the order of the steps.
pub fn take_recorded_inputs() -> Vec<(ControlInput, Command)> {
    RECORDED
        .lock()
        .map(|mut v| std::mem::take(&mut *v))
        .unwrap_or_default()
}

/// Called by `step`: keep `input` and its command while recording.
pub(crate) fn record(input: &ControlInput, command: &Command) {
    if RECORDING.load(Ordering::Relaxed)
        && let Ok(mut v) = RECORDED.lock()
    {
        v.push((*input, *command));
    }
}
