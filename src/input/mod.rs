//! Reading input files (TOML problem, platform and parameter files): the one
//! error type they all return, naming the file, the field and the line, and
//! the numeric checks every value read goes through.
//!
//! Every TOML error — syntax, unknown field, wrong type, bad enum value,
//! wrong array length, duplicate key, missing field — becomes a
//! [`FileError::Parse`] that names the key path as it is spelt in the file
//! (`geometry.Rb`, `sweep[2].name` for the second `[[sweep]]` table) as well
//! as the file and the line. Echoes of the user's text in messages are cut
//! to [`ECHO_LIMIT`] characters, so a 50 MB line is never printed back whole.

mod checks;
mod error;
mod names;
mod parse;
mod spans;

pub use checks::*;
pub use error::*;
pub use names::*;
pub use parse::*;
pub use spans::*;
