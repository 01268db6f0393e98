use super::error::FileError;

// ---------------------------------------------------------------------------
// Numeric checks. Each names the field and says the allowed range; the
// platform validation, the problem files and the command line's number
// arguments all use them, so one quantity has one rule and one message.
// ---------------------------------------------------------------------------

/// A finite number.
pub fn finite(field: &str, v: f64) -> Result<f64, FileError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!("must be a finite number (got {})", show(v)),
        ))
    }
}

/// A finite number `> 0`.
pub fn positive(field: &str, v: f64) -> Result<f64, FileError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!("must be positive (> 0; got {})", show(v)),
        ))
    }
}

/// A finite number in `[lo, hi]`; `what` says why the bounds (e.g. "degrees").
pub fn in_range(field: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<f64, FileError> {
    finite(field, v)?;
    if v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!(
                "must be in [{}, {}]{} (got {})",
                show(lo),
                show(hi),
                suffix(what),
                show(v)
            ),
        ))
    }
}

/// A finite number in `(lo, hi)` (both ends excluded).
pub fn in_open_range(field: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<f64, FileError> {
    finite(field, v)?;
    if v > lo && v < hi {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!(
                "must be strictly between {} and {}{} (got {})",
                show(lo),
                show(hi),
                suffix(what),
                show(v)
            ),
        ))
    }
}

/// A length `> 0` and at most `max` (e.g. a multiple of the platform's size).
pub fn length(field: &str, v: f64, max: f64, what: &str) -> Result<f64, FileError> {
    positive(field, v)?;
    if v <= max {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!(
                "must be at most {}{} (got {})",
                show(max),
                suffix(what),
                show(v)
            ),
        ))
    }
}

/// A count in `[lo, hi]` (list lengths, draws, grid points): the cap is in the message.
pub fn count(field: &str, n: u64, lo: u64, hi: u64) -> Result<u64, FileError> {
    if n >= lo && n <= hi {
        Ok(n)
    } else {
        Err(FileError::invalid(
            field,
            format!("must be between {lo} and {hi} (got {n})"),
        ))
    }
}

/// A number for a message: plain when moderate, in exponent form when huge
/// or tiny (so `1e308` prints as `1e308`, not as 309 digits).
pub fn show(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `text` with every number written at full length (a run of more than
/// 24 characters of digits, such as 1e308 printed as 309 digits or 1e-320
/// as 320 zeros) rewritten in the short form of [`show`]: the last guard of
/// every message a program prints, whatever formatted the number.
pub fn short_numbers(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let start = i;
        let starts_number = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if !starts_number {
            let ch = text[i..].chars().next().map_or(1, char::len_utf8);
            out.push_str(&text[i..i + ch]);
            i += ch;
            continue;
        }
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
            i += 1;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
        }
        let token = &text[start..i];
        let digits = token.bytes().filter(u8::is_ascii_digit).count();
        match token.parse::<f64>() {
            Ok(v) if digits > 24 => out.push_str(&show(v)),
            _ => out.push_str(token),
        }
    }
    out
}

fn suffix(what: &str) -> String {
    if what.is_empty() {
        String::new()
    } else {
        format!(" {what}")
    }
}

/// The largest magnitude of a length anywhere in a file (joint coordinates,
/// radii, leg limits), in the platform's unit. A bound on magnitudes keeps
/// every product and square of the kinematics finite (1e6² = 1e12); it is far
/// beyond any real platform in any of the supported units.
pub const MAX_LENGTH: f64 = 1e6;

/// The smallest characteristic size of a platform (largest joint radius) in
/// its unit: below this, round-off dominates every geometric test.
pub const MIN_SIZE: f64 = 1e-6;

/// The largest pose angle accepted on input, degrees. Angles beyond one turn
/// are refused rather than silently wrapped to another pose.
pub const MAX_ANGLE_DEG: f64 = 360.0;

/// The smallest relative tolerance a problem file may ask of an adaptive
/// computation (workspace volume, sweeps, design objectives): the standard
/// platform's volume reaches about 4e-4 at the panel budget, so a tolerance
/// much below that is never met; 1e-6 leaves room for finer budgets.
pub const MIN_TOLERANCE: f64 = 1e-6;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numeric_checks_name_the_field_and_range() {
        assert!(finite("a.b", f64::NAN)
            .unwrap_err()
            .to_string()
            .contains("`a.b`"));
        assert!(positive("x", -1.0)
            .unwrap_err()
            .to_string()
            .contains("must be positive"));
        assert!(positive("x", 0.0).is_err());
        assert_eq!(positive("x", 2.0).unwrap(), 2.0);
        let e = in_range("r", 400.0, -360.0, 360.0, "degrees").unwrap_err();
        assert!(e.to_string().contains("[-360, 360] degrees"), "{e}");
        assert!(in_open_range("r", 0.0, 0.0, 1.0, "").is_err());
        assert!(length("l", 1e308, 100.0, "(100 × the platform size)").is_err());
        assert!(count("n", 10_000_000, 1, 1_000_000)
            .unwrap_err()
            .to_string()
            .contains("1000000"));
    }

    #[test]
    fn long_numbers_are_shortened() {
        let huge = format!("got {} and {} ok", 1e308, 1e-320);
        let short = short_numbers(&huge);
        assert_eq!(short, "got 1e308 and 1e-320 ok", "{short}");
        assert_eq!(short_numbers("line 12: 0.5 of x2"), "line 12: 0.5 of x2");
        assert_eq!(short_numbers("é 3"), "é 3");
    }
}
