/// The library's fields (option names, e.g. `count`, `free`) and the flags
/// that set them: the one table by which the command line names a library
/// error's field as the user gave it. Library messages name fields in
/// backticks (`` `count` ``); the command line prints the flag instead.
pub const FLAGS: &[(&str, &str)] = &[
    ("count", "--count"),
    ("draws", "--draws"),
    ("candidates", "--candidates"),
    ("margin", "--margin"),
    ("max_angle", "--max-angle"),
    ("free", "--free"),
    ("max_iterations", "--max-iterations"),
    ("tsvd_tolerance", "--tsvd-tolerance"),
    ("tikhonov_weight", "--tikhonov-weight"),
    ("rank_tolerance", "--rank-tolerance"),
    ("residual", "--residual"),
    ("method", "--method"),
    ("model", "--model"),
    ("params", "--params"),
    ("seed", "--seed"),
    ("force", "--force"),
    ("out", "--out"),
    ("pose", "--pose"),
    ("poses", "--poses"),
    ("measurements", "MEASUREMENTS"),
    ("noise_position", "--noise-position"),
    ("noise_rotation", "--noise-rotation-deg"),
    ("noise_reading", "--noise-reading"),
    ("loss_scale", "--loss-scale"),
    ("tracker_start", "--tracker-frame"),
    ("target_start", "--target-offset"),
];

/// The flag that sets library field `field`, from [`FLAGS`].
pub fn flag_of(field: &str) -> Option<&'static str> {
    FLAGS.iter().find(|(f, _)| *f == field).map(|(_, g)| *g)
}

/// `message` with every backticked library field of [`FLAGS`] written as
/// its flag (`` `count` 30 `` → `--count 30`).
pub fn with_flags(message: &str) -> String {
    let mut out = message.to_string();
    for (f, g) in FLAGS {
        out = out.replace(&format!("`{f}`"), g);
    }
    out
}
