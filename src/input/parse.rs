use std::path::Path;

use super::error::FileError;

/// Longest echo of user text in a message (characters); longer text is cut
/// and marked with `…`.
pub const ECHO_LIMIT: usize = 120;

/// Largest input file read (bytes). Problem and platform files are a few
/// kilobytes; this bound keeps a mistaken `/dev/zero` or a log file from
/// filling memory.
pub const MAX_FILE_BYTES: u64 = 4 << 20;
/// The text of a file (at most [`MAX_FILE_BYTES`]; a longer file, or one that
/// never ends such as `/dev/zero`, is refused without reading it whole).
pub fn read_text(path: &Path) -> Result<String, FileError> {
    use std::io::Read;
    let io = |source| FileError::Io {
        file: path.to_path_buf(),
        source,
    };
    let f = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    f.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(FileError::Parse {
            file: path.to_path_buf(),
            line: None,
            field: None,
            message: format!(
                "file is larger than {} MiB; problem and platform files are small TOML files",
                MAX_FILE_BYTES >> 20
            ),
        });
    }
    String::from_utf8(bytes).map_err(|e| FileError::Parse {
        file: path.to_path_buf(),
        line: Some(line_of_bytes(e.as_bytes(), e.utf8_error().valid_up_to())),
        field: None,
        message: "not valid UTF-8 text".into(),
    })
}

fn line_of_bytes(b: &[u8], offset: usize) -> usize {
    b[..offset.min(b.len())]
        .iter()
        .filter(|&&c| c == b'\n')
        .count()
        + 1
}

/// Deserialise TOML `text` read from `file`, with the line and key path of any error.
pub fn from_toml<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T, FileError> {
    toml::from_str(text).map_err(|e| parse_error(text, file, &e))
}

/// Convert a toml error into a [`FileError::Parse`] with its line and key path.
pub fn parse_error(text: &str, file: &Path, e: &toml::de::Error) -> FileError {
    let message = truncate_echo(e.message().trim());
    let (line, field) = match e.span() {
        Some(s) => {
            let mut field = key_path(text, s.start);
            // A missing field is reported on its table: add the field's name.
            if let Some(name) = backticked(&message, "missing field `") {
                // toml reports a key missing from the document itself
                // with the empty span at 0: the key is then top-level.
                // The same for a span of the whole document (toml 0.9),
                // which would otherwise read as the first line's key
                // (`seed.platform` for a missing `platform`).
                if s.start == 0 && (s.end == 0 || s.end >= text.trim_end().len()) {
                    field = None;
                }
                field = Some(match field {
                    Some(t) if !t.is_empty() => format!("{t}.{name}"),
                    _ => name,
                });
            }
            (
                Some(line_of(text, s.start)),
                field.filter(|f| !f.is_empty()),
            )
        }
        None => (None, backticked(&message, "missing field `")),
    };
    FileError::Parse {
        file: file.to_path_buf(),
        line,
        field,
        message,
    }
}

fn backticked(message: &str, prefix: &str) -> Option<String> {
    let rest = message.strip_prefix(prefix)?;
    Some(rest.split('`').next()?.to_string())
}

/// `text` cut to [`ECHO_LIMIT`] characters (marked with `…` and the full length).
pub fn truncate_echo(text: &str) -> String {
    let n = text.chars().count();
    if n <= ECHO_LIMIT {
        return text.to_string();
    }
    let cut: String = text.chars().take(ECHO_LIMIT).collect();
    format!("{cut}… ({n} characters)")
}

/// The key path (`geometry.Rb`, `sweep[1].name`) of the TOML key or value at
/// byte `offset`, read from the table headers and `key =` lines above it.
/// Documented choice: this reads the text line by line rather than building
/// a second parse tree, so it handles the layout of this program's files
/// (headers, `key = value`, values continued over several lines) and gives
/// the table alone for a key inside an inline table.
pub fn key_path(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let mut table = String::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let mut last_key: Option<String> = None;
    let mut pos = 0;
    for raw in text.split_inclusive('\n') {
        let start = pos;
        pos += raw.len();
        let line = raw.trim();
        if start > offset {
            break;
        }
        if let Some(h) = line.strip_prefix("[[") {
            let name = unquote(h.split("]]").next().unwrap_or(""));
            let k = counts.entry(name.clone()).or_insert(0);
            table = format!("{name}[{k}]");
            *k += 1;
            last_key = None;
        } else if let Some(h) = line.strip_prefix('[') {
            table = unquote(h.split(']').next().unwrap_or(""));
            last_key = None;
        } else if let Some(eq) = line.find('=') {
            let key = &line[..eq];
            if !key.is_empty() && !key.starts_with('#') && !key.contains(['"', '\''])
                || is_quoted_key(key)
            {
                last_key = Some(unquote(key));
            }
        }
    }
    let path = match (table.is_empty(), last_key) {
        (true, Some(k)) => k,
        (false, Some(k)) => format!("{table}.{k}"),
        (_, None) => table,
    };
    Some(path)
}

/// The 1-based line where the key path `path` (`poses.count`,
/// `sweep[1].C`, a table `[poses]`) is set in `text`, read as
/// [`key_path`] reads it (the inverse of it): the location of a field
/// that a check after reading names (a product of sizes over its cap, an
/// error raised during the work), when no span was kept.
pub fn key_line(text: &str, path: &str) -> Option<usize> {
    let mut table = String::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if let Some(h) = line.strip_prefix("[[") {
            let name = unquote(h.split("]]").next().unwrap_or(""));
            let n = counts.entry(name.clone()).or_insert(0);
            table = format!("{name}[{n}]");
            *n += 1;
        } else if let Some(h) = line.strip_prefix('[') {
            table = unquote(h.split(']').next().unwrap_or(""));
        } else if let Some(eq) = line.find('=') {
            let key = &line[..eq];
            if !key.is_empty() && !key.starts_with('#') && !key.contains(['"', '\''])
                || is_quoted_key(key)
            {
                let key = unquote(key);
                let full = if table.is_empty() {
                    key
                } else {
                    format!("{table}.{key}")
                };
                if full == path {
                    return Some(k + 1);
                }
            }
            continue;
        } else {
            continue;
        }
        if table == path {
            return Some(k + 1);
        }
    }
    None
}

fn is_quoted_key(k: &str) -> bool {
    let k = k.trim();
    (k.starts_with('"') && k.ends_with('"')) || (k.starts_with('\'') && k.ends_with('\''))
}

fn unquote(k: &str) -> String {
    k.split('.')
        .map(|p| p.trim().trim_matches(['"', '\'']))
        .collect::<Vec<_>>()
        .join(".")
}

/// 1-based line number of a byte offset.
pub fn line_of(text: &str, offset: usize) -> usize {
    line_of_bytes(text.as_bytes(), offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct G {
        #[serde(rename = "Rb")]
        rb: f64,
        mode: Option<Mode>,
        v: Option<[f64; 3]>,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(rename_all = "lowercase")]
    enum Mode {
        A,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct T {
        name: String,
        geometry: G,
        #[serde(default)]
        sweep: Vec<S>,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct S {
        n: u32,
    }

    fn err(text: &str) -> FileError {
        from_toml::<T>(text, Path::new("f.toml")).unwrap_err()
    }

    #[test]
    fn a_missing_top_level_key_is_named_alone() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct T {
            seed: i64,
            platform: String,
            poses: Option<P>,
        }
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct P {
            count: i64,
        }
        let f = Path::new("s.toml");
        for text in ["seed = 1\n[poses]\ncount = 2\n", "seed = 1\n"] {
            let e = from_toml::<T>(text, f).unwrap_err();
            assert_eq!(e.field(), Some("platform"), "{text:?}: {e}");
        }
        // ... and a key missing from a table is named with its table.
        let e = from_toml::<T>("seed = 1\nplatform = \"p\"\n[poses]\n", f).unwrap_err();
        assert_eq!(e.field(), Some("poses.count"), "{e}");
    }

    #[test]
    fn key_lines_invert_key_paths() {
        let text = "name = \"a\"\n[poses]\ncount = 3\n\"max_angle_deg\" = 2\n[[sweep]]\nC = 1\n[[sweep]]\nC = 2\n";
        assert_eq!(key_line(text, "name"), Some(1));
        assert_eq!(key_line(text, "poses"), Some(2));
        assert_eq!(key_line(text, "poses.count"), Some(3));
        assert_eq!(key_line(text, "poses.max_angle_deg"), Some(4));
        assert_eq!(key_line(text, "sweep[1].C"), Some(8));
        assert_eq!(key_line(text, "count"), None);
        // The inverse of key_path at each key.
        for (k, l) in text.lines().enumerate().filter(|(_, l)| l.contains('=')) {
            let off: usize = text.lines().take(k).map(|l| l.len() + 1).sum();
            let path = key_path(text, off + l.len() / 2).unwrap();
            assert_eq!(key_line(text, &path), Some(k + 1), "{path}");
        }
    }

    #[test]
    fn line_numbers() {
        assert_eq!(line_of("a\nb\nc", 0), 1);
        assert_eq!(line_of("a\nb\nc", 2), 2);
        assert_eq!(line_of("a\nb\nc", 4), 3);
        assert_eq!(line_of("a\nb\nc", 99), 3);
    }

    #[test]
    fn parse_errors_carry_the_line() {
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct T {
            a: f64,
        }
        let e = from_toml::<T>("a = 1.0\nb = 2\n", Path::new("f.toml")).unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("f.toml:2: field `b`: unknown field `b`"),
            "{text}"
        );
    }

    #[test]
    fn every_kind_of_toml_error_names_the_key() {
        let cases = [
            ("name = \"t\"\n[geometry]\nRb = \"3.0\"\n", "geometry.Rb", 3),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\nmode = \"b\"\n",
                "geometry.mode",
                4,
            ),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\nv = [1.0, 2.0]\n",
                "geometry.v",
                4,
            ),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\nRb = 4.0\n",
                "geometry.Rb",
                4,
            ),
            ("name = \"t\"\n[geometry]\nmode = \"a\"\n", "geometry.Rb", 2),
            // A missing top-level key is the key, not `<first key>.<key>`.
            ("[geometry]\nRb = 3.0\n", "name", 1),
            ("name = 3\n[geometry]\nRb = 3.0\n", "name", 1),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\n[[sweep]]\nn = 1\n[[sweep]]\nn = -1\n",
                "sweep[1].n",
                7,
            ),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\nv = [\n 1.0,\n 2.0,\n \"x\"]\n",
                "geometry.v",
                7,
            ),
        ];
        for (text, field, line) in cases {
            let e = err(text);
            assert_eq!(e.field(), Some(field), "{text}: {e}");
            assert_eq!(e.line(), Some(line), "{text}: {e}");
            assert!(e.to_string().contains(&format!("field `{field}`")), "{e}");
        }
    }

    #[test]
    fn long_echoes_are_cut() {
        let long = "x".repeat(100_000);
        let e = err(&format!("name = \"t\"\n[geometry]\nRb = \"{long}\"\n"));
        let s = e.to_string();
        assert!(s.len() < 400, "{}", s.len());
        assert!(
            s.contains("100002 characters") || s.contains("characters)"),
            "{s}"
        );
    }

    #[test]
    fn read_text_is_bounded() {
        let e = read_text(Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("larger than"), "{e}");
    }
}
