use super::error::FileError;
use super::parse::truncate_echo;

/// Longest name that becomes a file or folder name (characters).
pub const MAX_NAME_CHARS: usize = 100;

/// Check a name that becomes a file or folder name (a problem's or
/// platform's `name`, a trajectory's name): not empty, at most
/// [`MAX_NAME_CHARS`] characters, no path separator, NUL or other control
/// character, not `.` or `..`, no leading `.` (hidden files and the
/// program's own markers), and none of `reserved` (e.g. the built-in figure
/// names of a report), compared without case.
pub fn file_name(field: &str, name: &str, reserved: &[&str]) -> Result<(), FileError> {
    let bad = |why: String| Err(FileError::invalid(field, why));
    if name.trim().is_empty() {
        return bad("must not be empty".into());
    }
    if name.chars().count() > MAX_NAME_CHARS {
        return bad(format!(
            "must be at most {MAX_NAME_CHARS} characters (got {}: `{}`)",
            name.chars().count(),
            truncate_echo(name)
        ));
    }
    if name.contains(['/', '\\']) || name.chars().any(char::is_control) {
        return bad(format!(
            "becomes a file name, so it must not contain '/', '\\', NUL or control characters (got `{}`)",
            truncate_echo(&name.escape_debug().to_string())
        ));
    }
    if name.starts_with('.') {
        return bad(format!(
            "becomes a file name, so it must not start with '.' (got `{}`)",
            truncate_echo(name)
        ));
    }
    if let Some(r) = reserved.iter().find(|r| r.eq_ignore_ascii_case(name)) {
        return bad(format!(
            "`{r}` is reserved for a file this program writes; choose another name"
        ));
    }
    Ok(())
}

/// Check a list of names for [`file_name`] and for duplicates (`field` is
/// given the 0-based index: `trajectory[1].name` for the second).
pub fn distinct_file_names<'a>(
    field: impl Fn(usize) -> String,
    names: impl IntoIterator<Item = &'a str>,
    reserved: &[&str],
) -> Result<(), FileError> {
    let mut seen: Vec<&str> = Vec::new();
    for (k, n) in names.into_iter().enumerate() {
        file_name(&field(k), n, reserved)?;
        if let Some(j) = seen.iter().position(|s| s.eq_ignore_ascii_case(n)) {
            return Err(FileError::invalid(
                field(k),
                format!(
                    "`{}` is also the name of entry {j}; names must be distinct",
                    truncate_echo(n)
                ),
            ));
        }
        seen.push(n);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_become_files() {
        assert!(file_name("name", "std-1", &[]).is_ok());
        for bad in ["", " ", "a/b", "a\\b", "a\0b", ".", "..", ".hidden", "a\nb"] {
            assert!(file_name("name", bad, &[]).is_err(), "{bad:?}");
        }
        assert!(file_name("name", &"x".repeat(101), &[]).is_err());
        let e = file_name("t.name", "Volume.svg", &["volume.svg"]).unwrap_err();
        assert!(e.to_string().contains("reserved"), "{e}");
        let e = distinct_file_names(|k| format!("trajectory[{k}].name"), ["a", "b", "a"], &[])
            .unwrap_err();
        assert_eq!(e.field(), Some("trajectory[2].name"));
    }
}
