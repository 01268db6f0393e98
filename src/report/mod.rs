//! The report folder writer: figures (SVG), the data behind them (CSV/JSON)
//! and a README.md listing every file and what it shows.
//!
//! Several commands can write into one folder (`reports/<problem name>/`):
//! each writes its own *section*; the index of sections is kept in
//! `index.json` and the README is regenerated from it, so a later command
//! does not drop what an earlier one wrote. Every file is written to a
//! temporary file in the same folder and renamed into place.

pub mod design;
pub mod svg;
pub mod workspace;

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Errors writing a report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error("plot: {0}")]
    Plot(String),
    /// Data could not be serialised.
    #[error("data: {0}")]
    Data(String),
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

/// Write `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let io = |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// CSV text from a header and rows of numbers.
pub fn csv_text(
    header: &[&str],
    rows: impl IntoIterator<Item = Vec<String>>,
) -> Result<String, ReportError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)
        .map_err(|e| ReportError::Data(e.to_string()))?;
    for r in rows {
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
    /// report in `dir` (created if needed).
    pub fn new(
        dir: impl Into<PathBuf>,
        key: impl Into<String>,
        title: impl Into<String>,
    ) -> Result<Self, ReportError> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|source| ReportError::Io {
            path: dir.clone(),
            source,
        })?;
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
        write_atomic(&self.dir.join(name), bytes)?;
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
        index.sections.insert(self.key.clone(), self.section);
        let text =
            serde_json::to_string_pretty(&index).map_err(|e| ReportError::Data(e.to_string()))?;
        write_atomic(&index_path, text.as_bytes())?;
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
        write_atomic(&self.dir.join("README.md"), md.as_bytes())?;
        Ok(self.dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        b.finish("Title", None).unwrap();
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
        assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains(".tmp")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
