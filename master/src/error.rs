//! The master's error type. Every variant names the file (or FMU / instance), the
//! element or variable, and what was expected.

use std::path::PathBuf;

/// Result alias for the master library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in loading, checking or running a scene.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Malformed XML.
    #[error("{}:{line}: XML error: {message}", file.display())]
    Xml {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// What the parser said.
        message: String,
    },
    /// The archive is not a readable zip file.
    #[error("{}: not a valid zip archive: {message}", path.display())]
    Archive {
        /// The archive.
        path: PathBuf,
        /// The zip reader's message.
        message: String,
    },
    /// An archive entry would be written outside the extraction folder (zip-slip) or is a link.
    #[error("{}: unsafe archive entry '{entry}': {reason}; refusing to extract", path.display())]
    UnsafeEntry {
        /// The archive.
        path: PathBuf,
        /// The entry name as stored.
        entry: String,
        /// Absolute path, `..` component or link.
        reason: &'static str,
    },
    /// modelDescription.xml content is invalid.
    #[error("{}:{line}: <{element}>: {message}", file.display())]
    ModelDescription {
        /// The file (inside the FMU).
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// The element.
        element: String,
        /// What was expected.
        message: String,
    },
    /// The shared library could not be opened.
    #[error("{}: cannot load FMU binary: {message}", path.display())]
    Library {
        /// The library path.
        path: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// A required FMI function is not exported by the binary.
    #[error("{}: binary does not export required function '{symbol}'", path.display())]
    MissingSymbol {
        /// The library path.
        path: PathBuf,
        /// The function name.
        symbol: String,
    },
    /// An FMI call returned Error or Fatal (or Discard where it can't be handled).
    #[error("instance '{instance}': {function} returned {status}{}", if message.is_empty() { String::new() } else { format!(": {message}") })]
    Fmi {
        /// The instance name.
        instance: String,
        /// The FMI function.
        function: &'static str,
        /// The status name.
        status: &'static str,
        /// Last logged message of the instance, if any.
        message: String,
    },
    /// An SSP scene is invalid.
    #[error("{}:{line}: <{element}>: {message}", file.display())]
    Scene {
        /// The SSD or SSV file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// Element (with its name attribute when it has one).
        element: String,
        /// What was expected.
        message: String,
    },
    /// Something the run itself cannot continue from.
    #[error("simulation stopped at t = {time}: {message}")]
    Simulation {
        /// Simulation time of the failure.
        time: f64,
        /// What happened.
        message: String,
    },
    /// A usage error (bad option value etc.).
    #[error("{0}")]
    Usage(String),
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}
