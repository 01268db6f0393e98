//! The `stewart-opt` command line: parse, call the library, print.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`stewart-opt ... | head`) instead of
    // panicking in `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    malloc_keep_heap();
    cli::main()
}

/// Keep freed heap memory for reuse instead of handing it back at once
/// (glibc only). glibc's defaults trim the top of the heap whenever 128 kB
/// are free there, so a command that allocates and frees a few hundred kB
/// in a loop (each Levenberg–Marquardt iteration of `identify` builds and
/// drops its Jacobian and normal matrix) gives the pages back and faults
/// them in again, zeroed, on the next iteration: measured on the seed's
/// Case 2, 36 `brk` calls and 499 page faults a run, against 3 and 348
/// with these settings (`reports/BENCHMARKS.md`, round 6). At most 32 MB
/// of free memory stay with the process; the answer does not change.
/// Setting the trim threshold switches off glibc's sliding mmap threshold,
/// so it is set to that threshold's own ceiling (32 MB on 64-bit): a large
/// campaign's Jacobian of a few MB is reused from the heap, as glibc's
/// sliding threshold would have it after the first free, instead of being
/// mapped and faulted in anew each iteration.
fn malloc_keep_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; called before any
    // thread starts.
    unsafe {
        libc::mallopt(libc::M_TRIM_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TOP_PAD, 16 << 20);
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
    }
}
