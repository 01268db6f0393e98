//! The report folder writer: figures (SVG), the data behind them (CSV/JSON)
//! and a README.md listing every file and what it shows.
//!
//! Several commands can write into one folder (`reports/<problem name>/`):
//! each writes its own *section*; the index of sections is kept in
//! `index.json` and the README is regenerated from it, so a later command
//! does not drop what an earlier one wrote.
//!
//! # Output safety: one mechanism for every command
//!
//! 1. **Check before work.** A command calls [`OutputDir::check`] on its
//!    output folder right after reading its input and before computing
//!    anything; a path that cannot be used is a [`ReportError::Refused`]
//!    (the CLI exits 2), and nothing is written.
//! 2. **Never overwrite a user's file.** A folder is used only when it does
//!    not exist yet, is empty, or holds the marker file [`MARKER`] that this
//!    program leaves in every folder it writes; anything else is refused
//!    unless the user passes `--force` ([`OutputDir::check`] with `force`).
//! 3. **Atomic files.** Every file is written to a temporary name in the
//!    same folder and renamed into place, so a reader never sees half a
//!    file. A lone file ([`write_atomic`]) is flushed before its rename; a
//!    report's files are not flushed one by one: [`Report::finish`] flushes
//!    the folder once ([`sync_dir`]) after the last rename.
//!
//! ```no_run
//! # use stewart_opt::report::{OutputDir, Report};
//! let out = OutputDir::check("reports/my-problem", false)?; // before the work
//! // ... compute ...
//! let mut r = Report::in_dir(&out, "workspace", "Workspace")?;
//! r.file("data.csv", b"x,y\n1,2\n", "numbers")?;
//! r.finish("My problem", None)?;
//! # Ok::<(), stewart_opt::report::ReportError>(())
//! ```

pub mod accuracy;
pub mod design;
pub mod design_figures;
pub mod error;
pub mod front;
pub mod identify;
pub mod observe;
pub mod select;
pub mod svg;
pub mod task_box;
pub mod workspace;

pub use error::ReportError;

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The marker file this program leaves in every report folder it writes;
/// a folder holding it may be written again without `--force`.
pub const MARKER: &str = ".stewart-opt-report";

/// File names every report folder reserves for itself (the index, the
/// README and the marker): a figure, data file or name from a problem
/// file may not take them.
pub const RESERVED: [&str; 3] = ["README.md", "index.json", MARKER];

/// A report folder that has been checked to be usable (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputDir {
    dir: PathBuf,
}

impl OutputDir {
    /// Check that `dir` can receive a report, without writing anything in
    /// it: it must be a folder (or not exist, with its nearest existing
    /// ancestor a writable folder), be writable, and be empty or hold
    /// [`MARKER`] — unless `force`, which allows a folder with other files
    /// (files of the same names are then replaced).
    pub fn check(dir: impl Into<PathBuf>, force: bool) -> Result<Self, ReportError> {
        let dir: PathBuf = dir.into();
        let refuse = |reason: String| ReportError::Refused {
            path: dir.clone(),
            reason,
        };
        if dir.as_os_str().is_empty() {
            return Err(refuse("the output folder name is empty".into()));
        }
        match std::fs::metadata(&dir) {
            Ok(m) if !m.is_dir() => {
                return Err(refuse("exists and is not a folder; give a folder".into()))
            }
            Ok(_) => {
                let entries: Vec<String> = std::fs::read_dir(&dir)
                    .map_err(|e| refuse(format!("cannot list the folder: {e}")))?
                    .filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect();
                if !entries.is_empty() && !entries.iter().any(|e| e == MARKER) && !force {
                    let mut shown: Vec<&str> = entries.iter().map(String::as_str).take(3).collect();
                    shown.sort();
                    return Err(refuse(format!(
                        "the folder holds files this program did not write ({}{}); choose an empty or new folder, or allow writing into it (`force`) (files of the same names are replaced)",
                        shown.join(", "),
                        if entries.len() > 3 { ", …" } else { "" }
                    )));
                }
                probe_writable(&dir)
                    .map_err(|e| refuse(format!("cannot write in the folder: {e}")))?;
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let mut up = dir.parent();
                loop {
                    match up {
                        Some(p) if p.as_os_str().is_empty() => {
                            up = Some(Path::new("."));
                        }
                        Some(p) => match std::fs::metadata(p) {
                            Ok(m) if m.is_dir() => {
                                probe_writable(p).map_err(|e| {
                                    refuse(format!(
                                        "cannot create the folder in {}: {e}",
                                        p.display()
                                    ))
                                })?;
                                break;
                            }
                            Ok(_) => {
                                return Err(refuse(format!(
                                    "cannot create the folder: {} is a file",
                                    p.display()
                                )))
                            }
                            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                                up = p.parent();
                            }
                            Err(e) => {
                                return Err(refuse(format!(
                                    "cannot create the folder: {}: {e}",
                                    p.display()
                                )))
                            }
                        },
                        None => return Err(refuse("no existing parent folder".into())),
                    }
                }
            }
            Err(e) => return Err(refuse(format!("cannot use the path: {e}"))),
        }
        Ok(OutputDir { dir })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Create the folder (and its parents) and leave the marker in it.
    pub fn create(&self) -> Result<&Path, ReportError> {
        std::fs::create_dir_all(&self.dir).map_err(|source| ReportError::Io {
            path: self.dir.clone(),
            source,
        })?;
        let marker = self.dir.join(MARKER);
        if !marker.exists() {
            write_atomic(
                &marker,
                b"This folder is written by stewart-opt; it may be rewritten by later runs without --force.\n",
            )?;
        }
        Ok(&self.dir)
    }
}

/// Create and remove a probe file in `dir`: the one sure test of writing.
fn probe_writable(dir: &Path) -> std::io::Result<()> {
    let p = dir.join(format!(".stewart-opt-probe{}", std::process::id()));
    std::fs::write(&p, b"")?;
    std::fs::remove_file(&p)
}

/// Check a file name a report writes: a plain name (no folder part, no
/// leading `.`, no control characters).
fn check_entry_name(name: &str) -> Result<(), ReportError> {
    crate::input::file_name("file", name, &[])
        .map_err(|e| ReportError::Data(format!("report file name: {}", e.message())))
}

/// One file of a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// File name inside the report folder.
    pub file: String,
    /// What it shows.
    pub description: String,
}

/// One command's part of a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Section {
    /// Heading.
    pub title: String,
    /// Markdown text under the heading (results, settings).
    pub text: String,
    /// Files.
    pub entries: Vec<Entry>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
struct Index {
    title: String,
    notes: Option<String>,
    sections: BTreeMap<String, Section>,
}

/// Writes one section of the report folder `dir`.
#[derive(Debug)]
pub struct Report {
    dir: PathBuf,
    key: String,
    section: Section,
}

/// Write `bytes` to `path` through a temporary file in the same folder,
/// flushed to disk, and a rename: the file is replaced whole or not at all.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    write_renamed(path, bytes, true)
}

/// Flush the folder `dir` itself to disk (its entries: the renames into
/// it). A report's files are written without a flush each and the folder
/// is flushed once, by [`Report::finish`] (issue 16, item 7: a sync per
/// file was most of a short command's time).
pub fn sync_dir(dir: &Path) -> Result<(), ReportError> {
    let io = |source| ReportError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let d = std::fs::File::open(dir).map_err(io)?;
    match d.sync_all() {
        // Some filesystems cannot flush a folder handle; the renames are
        // then as durable as that filesystem makes them.
        Err(e) if e.kind() == std::io::ErrorKind::InvalidInput => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => Ok(()),
        r => r.map_err(io),
    }
}

/// Write through a temporary name in the same folder and a rename (whole
/// or not at all); `sync`: flush the file's data before the rename.
fn write_renamed(path: &Path, bytes: &[u8], sync: bool) -> Result<(), ReportError> {
    use std::io::Write;
    let io = |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if sync {
            f.sync_all()?;
        }
        Ok(())
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// CSV text from a header and rows of numbers. A cell that is a non-finite
/// number (`NaN`, `inf`, `-inf`) is written empty: a report never carries
/// NaN or infinity (a missing value reads as empty in every CSV reader).
pub fn csv_text(
    header: &[&str],
    rows: impl IntoIterator<Item = Vec<String>>,
) -> Result<String, ReportError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)
        .map_err(|e| ReportError::Data(e.to_string()))?;
    for mut r in rows {
        for cell in r.iter_mut() {
            if cell.parse::<f64>().is_ok_and(|v| !v.is_finite()) {
                cell.clear();
            }
        }
        w.write_record(&r)
            .map_err(|e| ReportError::Data(e.to_string()))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| ReportError::Data(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| ReportError::Data(e.to_string()))
}

impl Report {
    /// Start the section `key` (e.g. `"workspace"`) titled `title` of the
    /// report in `dir`, after the check of [`OutputDir::check`] without
    /// `--force` (a folder with a user's files is refused). Commands check
    /// the folder before their work and use [`Report::in_dir`].
    pub fn new(
        dir: impl Into<PathBuf>,
        key: impl Into<String>,
        title: impl Into<String>,
    ) -> Result<Self, ReportError> {
        Self::in_dir(&OutputDir::check(dir, false)?, key, title)
    }

    /// Start the section `key` of the report in the checked folder `out`
    /// (created, with its marker, now).
    pub fn in_dir(
        out: &OutputDir,
        key: impl Into<String>,
        title: impl Into<String>,
    ) -> Result<Self, ReportError> {
        let dir = out.create()?.to_path_buf();
        Ok(Report {
            dir,
            key: key.into(),
            section: Section {
                title: title.into(),
                ..Default::default()
            },
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Add Markdown text to the section.
    pub fn text(&mut self, markdown: &str) {
        self.section.text.push_str(markdown);
        if !markdown.ends_with('\n') {
            self.section.text.push('\n');
        }
    }

    /// Write a file and list it.
    pub fn file(&mut self, name: &str, bytes: &[u8], description: &str) -> Result<(), ReportError> {
        check_entry_name(name)?;
        if RESERVED.iter().any(|r| r.eq_ignore_ascii_case(name)) {
            return Err(ReportError::Data(format!(
                "report file name `{name}` is reserved for the report's own index"
            )));
        }
        write_renamed(&self.dir.join(name), bytes, false)?;
        self.section.entries.retain(|e| e.file != name);
        self.section.entries.push(Entry {
            file: name.into(),
            description: description.into(),
        });
        Ok(())
    }

    /// Draw a plot to `name` (SVG) and list it.
    pub fn plot(
        &mut self,
        name: &str,
        plot: &svg::Plot,
        description: &str,
    ) -> Result<(), ReportError> {
        let s = svg::render(plot)?;
        self.file(name, s.as_bytes(), description)
    }

    /// Draw plots as panels of one figure to `name` (SVG, see
    /// [`svg::render_panels`]) and list it.
    pub fn panels(
        &mut self,
        name: &str,
        title: &str,
        panels: &[svg::Plot],
        description: &str,
    ) -> Result<(), ReportError> {
        let s = svg::render_panels(title, panels)?;
        self.file(name, s.as_bytes(), description)
    }

    /// Write CSV data and list it.
    pub fn csv(
        &mut self,
        name: &str,
        header: &[&str],
        rows: impl IntoIterator<Item = Vec<String>>,
        description: &str,
    ) -> Result<(), ReportError> {
        let text = csv_text(header, rows)?;
        self.file(name, text.as_bytes(), description)
    }

    /// Write a JSON value and list it.
    pub fn json(
        &mut self,
        name: &str,
        value: &serde_json::Value,
        description: &str,
    ) -> Result<(), ReportError> {
        let text =
            serde_json::to_string_pretty(value).map_err(|e| ReportError::Data(e.to_string()))?;
        self.file(name, text.as_bytes(), description)
    }

    /// The section of the same key as the folder's index holds it now
    /// (written by an earlier run), if any: a partial run (e.g. `sweep
    /// --only`) merges its part into it instead of replacing it.
    pub fn previous(&self) -> Option<Section> {
        let text = std::fs::read_to_string(self.dir.join("index.json")).ok()?;
        let mut index: Index = serde_json::from_str(&text).ok()?;
        index.sections.remove(&self.key)
    }

    /// Replace the section's files list and text (after a merge with
    /// [`Report::previous`]; files must have been written by this or an
    /// earlier run).
    pub fn set_contents(&mut self, text: String, entries: Vec<Entry>) {
        self.section.text = text;
        self.section.entries = entries;
    }

    /// The section being written.
    pub fn section(&self) -> &Section {
        &self.section
    }

    /// Store the section in the folder's index and regenerate README.md
    /// (`title` heads the README; `notes`, if given, are placed under it).
    pub fn finish(self, title: &str, notes: Option<&str>) -> Result<PathBuf, ReportError> {
        let index_path = self.dir.join("index.json");
        let mut index: Index = std::fs::read_to_string(&index_path)
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok())
            .unwrap_or_default();
        index.title = title.into();
        if let Some(n) = notes {
            index.notes = Some(n.into());
        }
        // Files this section listed before and no longer writes would be
        // left behind unlisted (e.g. `identify_errors.svg` of a run with
        // `--truth`, then a run without): remove them, unless another
        // section lists them. Only files this program listed are touched.
        if let Some(old) = index.sections.get(&self.key) {
            for e in &old.entries {
                let kept = self.section.entries.iter().any(|n| n.file == e.file)
                    || index
                        .sections
                        .iter()
                        .any(|(k, s)| k != &self.key && s.entries.iter().any(|n| n.file == e.file));
                if !kept && check_entry_name(&e.file).is_ok() {
                    let _ = std::fs::remove_file(self.dir.join(&e.file));
                }
            }
        }
        index.sections.insert(self.key.clone(), self.section);
        let text =
            serde_json::to_string_pretty(&index).map_err(|e| ReportError::Data(e.to_string()))?;
        write_renamed(&index_path, text.as_bytes(), false)?;
        let mut md = format!("# {}\n\n", index.title);
        if let Some(n) = &index.notes {
            md.push_str(n.trim_end());
            md.push_str("\n\n");
        }
        md.push_str("Generated by stewart-opt; `index.json` lists the sections below.\n");
        for s in index.sections.values() {
            md.push_str(&format!("\n## {}\n\n", s.title));
            if !s.text.is_empty() {
                md.push_str(s.text.trim_end());
                md.push_str("\n\n");
            }
            md.push_str("| file | what it shows |\n|---|---|\n");
            for e in &s.entries {
                md.push_str(&format!(
                    "| [{0}]({0}) | {1} |\n",
                    e.file,
                    e.description.replace('|', "\\|")
                ));
            }
        }
        write_renamed(&self.dir.join("README.md"), md.as_bytes(), false)?;
        // One flush of the folder for every file of the section.
        sync_dir(&self.dir)?;
        Ok(self.dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The files of a section are renamed into place without a flush each
    /// (one flush of the folder at the end): every file whole, no
    /// temporary left, a rewrite replaces the old contents.
    #[test]
    fn files_are_renamed_into_place_and_the_folder_synced_once() {
        let base = std::env::temp_dir().join(format!("stewart-sync-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        for round in 0..2 {
            let mut r = Report::new(&base, "k", "t").unwrap();
            for i in 0..5 {
                r.file(
                    &format!("f{i}.csv"),
                    format!("{round},{i}\n").as_bytes(),
                    "d",
                )
                .unwrap();
            }
            r.finish("T", None).unwrap();
            for i in 0..5 {
                let t = std::fs::read_to_string(base.join(format!("f{i}.csv"))).unwrap();
                assert_eq!(t, format!("{round},{i}\n"));
            }
            let names: Vec<String> = std::fs::read_dir(&base)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            assert!(!names.iter().any(|n| n.contains(".tmp")), "{names:?}");
            assert_eq!(names.len(), 5 + 3, "{names:?}");
        }
        sync_dir(&base).unwrap();
        assert!(sync_dir(&base.join("missing")).is_err());
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn output_dir_rules() {
        let base = std::env::temp_dir().join(format!("stewart-outdir-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        // new, empty: fine; nothing is created by the check
        let new = base.join("a/b");
        OutputDir::check(&new, false).unwrap();
        assert!(!base.join("a").exists());
        // a file, or under a file: refused
        std::fs::write(base.join("f"), "x").unwrap();
        assert!(matches!(
            OutputDir::check(base.join("f"), true),
            Err(ReportError::Refused { .. })
        ));
        assert!(matches!(
            OutputDir::check(base.join("f/sub"), true),
            Err(ReportError::Refused { .. })
        ));
        // a user's folder: refused unless forced
        let user = base.join("user");
        std::fs::create_dir_all(&user).unwrap();
        std::fs::write(user.join("notes.txt"), "mine").unwrap();
        let e = OutputDir::check(&user, false).unwrap_err().to_string();
        assert!(e.contains("`force`") && e.contains("notes.txt"), "{e}");
        assert!(Report::new(&user, "k", "t").is_err());
        let forced = OutputDir::check(&user, true).unwrap();
        forced.create().unwrap();
        // now marked: accepted without force, and the user's file is intact
        OutputDir::check(&user, false).unwrap();
        assert_eq!(
            std::fs::read_to_string(user.join("notes.txt")).unwrap(),
            "mine"
        );
        // reserved and path-like entry names are refused
        let mut r = Report::in_dir(&forced, "k", "t").unwrap();
        for bad in ["README.md", "index.json", "../x.csv", "a/b.csv", ".hidden"] {
            assert!(r.file(bad, b"x", "d").is_err(), "{bad}");
        }
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn sections_accumulate_in_the_readme() {
        let dir = std::env::temp_dir().join(format!("stewart-report-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut a = Report::new(&dir, "a", "First").unwrap();
        a.csv(
            "a.csv",
            &["x", "y"],
            vec![vec!["1".into(), "2".into()]],
            "numbers",
        )
        .unwrap();
        a.finish("Title", Some("Notes here.")).unwrap();
        let mut b = Report::new(&dir, "b", "Second").unwrap();
        b.file("b.txt", b"hi", "greeting").unwrap();
        b.file("orphan.txt", b"old", "only in the first run")
            .unwrap();
        b.finish("Title", None).unwrap();
        assert!(dir.join("orphan.txt").exists());
        // the same section again without orphan.txt: the file goes too
        let mut b = Report::new(&dir, "b", "Second").unwrap();
        b.file("b.txt", b"hi", "greeting").unwrap();
        b.finish("Title", None).unwrap();
        assert!(!dir.join("orphan.txt").exists() && dir.join("b.txt").exists());
        assert!(dir.join("a.csv").exists(), "another section's file stays");
        let md = std::fs::read_to_string(dir.join("README.md")).unwrap();
        assert!(
            md.contains("## First")
                && md.contains("[a.csv](a.csv)")
                && md.contains("## Second")
                && md.contains("Notes here.")
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("a.csv")).unwrap(),
            "x,y\n1,2\n"
        );
        assert_eq!(
            csv_text(
                &["a", "b"],
                vec![
                    vec!["NaN".into(), "-inf".into()],
                    vec!["1".into(), "x".into()]
                ]
            )
            .unwrap(),
            "a,b\n,\n1,x\n"
        );
        assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains(".tmp")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
