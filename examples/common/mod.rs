//! Helpers shared by the examples that write data files
//! (`calibration_case.rs`, `tracker_campaign.rs`). Included with
//! `#[path = "common/mod.rs"] mod common;` (so that a test including an
//! example by its path finds it too).

use std::path::Path;

/// Write `files` (name, contents) into the folder `out` (created when
/// missing), never overwriting: every file is checked before any is
/// written, one with other contents is an error, and when every file is
/// already there with the same contents (a repeated run) nothing is
/// written and "up to date" is said. Returns whether the files were
/// written.
pub fn write_files(
    out: &Path,
    files: &[(&str, String)],
) -> Result<bool, Box<dyn std::error::Error>> {
    let mut same = 0;
    for (name, text) in files {
        match std::fs::read(out.join(name)) {
            Ok(old) if old == text.as_bytes() => same += 1,
            Ok(_) => {
                return Err(format!(
                    "{} exists with other contents; not overwritten (choose another OUT_DIR)",
                    out.join(name).display()
                )
                .into())
            }
            Err(_) => {}
        }
    }
    if same == files.len() {
        eprintln!("{}: up to date", out.display());
        return Ok(false);
    }
    std::fs::create_dir_all(out)?;
    for (name, text) in files {
        std::fs::write(out.join(name), text)?;
    }
    Ok(true)
}
