//! The CSV readers of poses and readings under hostile input: every case
//! ends promptly with a bad-input error (exit code 2 on the command line)
//! that names the file and the line or the cap, echoes at most a short
//! piece of the file, and never panics.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use stewart_opt::input::FileError;
use stewart_opt::poses::csv::{read_rows_from, ECHO_CHARS};
use stewart_opt::poses::{read_poses, read_readings, CsvLimits, POSE_COLUMNS, READING_COLUMNS};

const BIN: &str = env!("CARGO_BIN_EXE_stewart-opt");

fn standard() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("problems/standard.toml")
        .display()
        .to_string()
}

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stewart-hostile-readers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn poses_err(text: &str) -> String {
    read_rows_from(
        text.as_bytes(),
        Path::new("p.csv"),
        &POSE_COLUMNS,
        &CsvLimits::default(),
    )
    .unwrap_err()
    .to_string()
}

#[test]
fn malformed_rows_name_the_line_and_column() {
    let h = "x,y,z,roll_deg,pitch_deg,yaw_deg\n";
    let cases = [
        (
            format!("{h}0,0,5,0,0,0\n0,0,NaN,0,0,0\n"),
            "p.csv:3: column `z`: must be finite",
        ),
        (
            format!("{h}0,0,5,0,0,inf\n"),
            "p.csv:2: column `yaw_deg`: must be finite",
        ),
        (format!("{h}0,0,5,0,0,-infinity\n"), "must be finite"),
        (format!("{h}0,0,5,0,0,1e999\n"), "must be finite"),
        (
            format!("{h}0,0,five,0,0,0\n"),
            "p.csv:2: column `z`: 'five' is not a number",
        ),
        (
            format!("{h}0,0,5,0,0\n"),
            "p.csv:2: row has 5 fields, the header has 6",
        ),
        (format!("{h}0,0,5,0,0,0,7\n"), "row has 7 fields"),
        (format!("{h}0,0,,0,0,0\n"), "column `z`: '' is not a number"),
        // Quoted cells are accepted (issue 20); an unterminated quote is not.
        (
            format!("{h}\"0,0,5,0,0,0\n"),
            "p.csv:2: cell 1 has no closing quote",
        ),
        (
            format!("{h}\"0\",0,\"five\",0,0,0\n"),
            "p.csv:2: column `z`: 'five' is not a number",
        ),
        (format!("{h}# only a comment\n"), "no data rows"),
        (String::new(), "no header line"),
        (
            "x,x,z,roll_deg,pitch_deg,yaw_deg\n".into(),
            "p.csv:1: column `x` appears twice",
        ),
        (
            "x,y,z,roll,pitch,yaw\n".into(),
            "p.csv:1: unknown column `roll`",
        ),
    ];
    for (text, needle) in cases {
        let e = poses_err(&text);
        assert!(e.contains(needle), "{text:?}: {e}");
    }
    let bad_utf8 = b"x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,\xff,0,0,0\n";
    let e = read_rows_from(
        &bad_utf8[..],
        Path::new("p.csv"),
        &POSE_COLUMNS,
        &CsvLimits::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("UTF-8") && e.contains(":2"), "{e}");
}

#[test]
fn good_files_keep_their_line_numbers_and_values() {
    let text =
        "# poses\nyaw_deg,x,y,z,roll_deg,pitch_deg\n\n3, 0.5 ,-0.25,5,10,-2\n# mid\n0,0,0,6,0,0\n";
    let p = tmp("good.csv", text.as_bytes());
    let rows = read_poses(&p, &CsvLimits::default()).unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0].0, 4);
    assert_eq!(rows[1].0, 6);
    let a = rows[0].1.to_array_deg();
    let expect = [0.5, -0.25, 5.0, 10.0, -2.0, 3.0];
    for k in 0..6 {
        assert!((a[k] - expect[k]).abs() < 1e-12, "{k}: {a:?}");
    }
    let legs = tmp("legs.csv", b"l1,l2,l3,l4,l5,l6\n5,5.5,6,6.5,7,7.25\n");
    let r = read_readings(&legs, &CsvLimits::default()).unwrap();
    assert_eq!(r[0].1[5], 7.25);
}

#[test]
fn caps_bound_lines_rows_and_echoes() {
    // Rows: the cap is in the message.
    let limits = CsvLimits {
        max_line_bytes: 4096,
        max_rows: 3,
    };
    let text = "l1,l2,l3,l4,l5,l6\n".to_string() + &"5,5,5,5,5,5\n".repeat(5);
    let e = read_rows_from(
        text.as_bytes(),
        Path::new("r.csv"),
        &READING_COLUMNS,
        &limits,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("more than 3 lines") && e.contains("r.csv"),
        "{e}"
    );
    let ok = "l1,l2,l3,l4,l5,l6\n".to_string() + &"5,5,5,5,5,5\n".repeat(3);
    assert_eq!(
        read_rows_from(ok.as_bytes(), Path::new("r.csv"), &READING_COLUMNS, &limits)
            .unwrap()
            .len(),
        3
    );
    // Endless blank lines end at the row cap, not never.
    let blank = std::io::repeat(b'\n').take(1 << 40);
    let e = read_rows_from(blank, Path::new("b.csv"), &READING_COLUMNS, &limits)
        .unwrap_err()
        .to_string();
    assert!(e.contains("more than 3 lines"), "{e}");
    // A 50 MB header line: the cap in the message, the line not echoed.
    let header = std::io::repeat(b'a')
        .take(50 << 20)
        .chain(&b"\n5,5,5,5,5,5\n"[..]);
    let start = Instant::now();
    let e = read_rows_from(
        header,
        Path::new("h.csv"),
        &READING_COLUMNS,
        &CsvLimits::default(),
    )
    .unwrap_err();
    assert!(start.elapsed() < Duration::from_secs(5));
    let msg = e.to_string();
    assert!(msg.contains("line 1 is longer than 4096 bytes"), "{msg}");
    assert!(msg.len() < 200, "{} bytes", msg.len());
    assert!(matches!(e, FileError::Parse { .. }));
    // A long unknown column within the line cap is echoed cut short.
    let long = format!("{},l2,l3,l4,l5,l6\n5,5,5,5,5,5\n", "q".repeat(3000));
    let e = read_rows_from(
        long.as_bytes(),
        Path::new("c.csv"),
        &READING_COLUMNS,
        &CsvLimits::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("unknown column") && e.contains('…'), "{e}");
    assert!(!e.contains(&"q".repeat(ECHO_CHARS + 1)), "{e}");
    // A long bad value, likewise.
    let long = format!("l1,l2,l3,l4,l5,l6\n{},5,5,5,5,5\n", "7".repeat(200) + "x");
    let e = read_rows_from(
        long.as_bytes(),
        Path::new("v.csv"),
        &READING_COLUMNS,
        &CsvLimits::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("v.csv:2: column `l1`") && e.len() < 200, "{e}");
    // Nonsense limits are refused.
    assert!(CsvLimits {
        max_line_bytes: 0,
        max_rows: 1
    }
    .validate()
    .is_err());
}

fn run(args: &[&str]) -> (Option<i32>, String, String, Duration) {
    let start = Instant::now();
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        start.elapsed(),
    )
}

#[test]
fn dev_zero_and_huge_lines_end_promptly_with_exit_2() {
    let p = standard();
    for args in [
        vec!["ik", p.as_str(), "--poses", "/dev/zero"],
        vec!["check", p.as_str(), "--poses", "/dev/zero"],
        vec!["fk", p.as_str(), "--lengths", "/dev/zero"],
    ] {
        let (code, stdout, stderr, t) = run(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("/dev/zero") && stderr.contains("longer than 4096 bytes"),
            "{stderr}"
        );
        assert!(t < Duration::from_secs(10), "{args:?} took {t:?}");
        assert!(stderr.len() < 500 && stdout.len() < 500);
    }
    let big = tmp("big_header.csv", &[b'x'; 2 << 20]);
    let (code, _, stderr, _) = run(&["ik", p.as_str(), "--poses", big.to_str().unwrap()]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("big_header.csv") && stderr.len() < 500,
        "{} bytes",
        stderr.len()
    );
    let nan = tmp(
        "nan.csv",
        b"x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,nan,0,0,0\n",
    );
    let (code, stdout, stderr, _) =
        run(&["ik", p.as_str(), "--poses", nan.to_str().unwrap(), "--json"]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("nan.csv:2: column `z`: must be finite"),
        "{stderr}"
    );
    assert!(!stdout.contains("NaN"));
    let missing = run(&["fk", p.as_str(), "--lengths", "/nonexistent/legs.csv"]);
    assert_eq!(missing.0, Some(2));
    assert!(missing.2.contains("/nonexistent/legs.csv"), "{}", missing.2);
}
