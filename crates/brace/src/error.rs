//! What kind of failure an error is, for callers that answer each kind differently (the Python
//! package raises `brace.InputError`, `brace.SimulationError` or `brace.FileError` by it).
//!
//! Every error type of the library has a `kind()`: [`ErrorKind::Input`] for a bad file, key,
//! value or shape (fix the input), [`ErrorKind::Numerical`] for a computation that failed on
//! valid input (a singular system, a step that fell below its floor), [`ErrorKind::Io`] for a
//! file that cannot be read or written.

/// The kind of a failure; see the module documentation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// A bad file, key, value or shape: the input must change.
    Input,
    /// The computation failed on input that passed its checks.
    Numerical,
    /// A file could not be read or written.
    Io,
}

impl ErrorKind {
    /// The kind as Python's exceptions name it: `input`, `numerical` or `io`.
    pub fn name(self) -> &'static str {
        match self {
            ErrorKind::Input => "input",
            ErrorKind::Numerical => "numerical",
            ErrorKind::Io => "io",
        }
    }
}
