/// Set once the JSON object has been printed (by [`main`] at the end, or
/// by the panic hook), so that stdout holds exactly one object.
pub(super) static JSON_PRINTED: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// A command's JSON result, held until the command returns: [`main`]
/// prints it then, with the command's error (if it then fails, e.g. a
/// target outside the workspace or rows that did not converge) added as
/// its `error` key — one mechanism for every command that reports a
/// result and fails.
static JSON_RESULT: std::sync::Mutex<Option<serde_json::Value>> = std::sync::Mutex::new(None);

/// Set the command's JSON result (printed by [`main`] as the single
/// object on stdout).
pub fn print_json(value: &serde_json::Value) {
    if let Ok(mut r) = JSON_RESULT.lock() {
        *r = Some(value.clone());
    }
}

/// Print `value` as the single JSON object on stdout (once).
pub(super) fn emit_json(value: &serde_json::Value) {
    if !JSON_PRINTED.swap(true, std::sync::atomic::Ordering::SeqCst) {
        println!(
            "{}",
            serde_json::to_string_pretty(value).unwrap_or_else(|_| "{}".into())
        );
    }
}

pub(super) fn take_json_result() -> Option<serde_json::Value> {
    JSON_RESULT.lock().ok().and_then(|mut r| r.take())
}
