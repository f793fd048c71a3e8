//! Scene loading errors. Every error names the file and, where there is one, the line and
//! column, and says what was expected.

use std::fmt;
use std::path::PathBuf;

/// A position in a source file (1-based line and column).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SourceLocation {
    /// The file.
    pub file: PathBuf,
    /// Line and column, when known.
    pub pos: Option<(u32, u32)>,
}

impl fmt::Display for SourceLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.pos {
            Some((l, c)) => write!(f, "{}:{}:{}", self.file.display(), l, c),
            None => write!(f, "{}", self.file.display()),
        }
    }
}

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read")]
    Io {
        /// The file.
        file: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// The XML is malformed.
    #[error("{at}: malformed XML: {message}")]
    Xml {
        /// Where.
        at: SourceLocation,
        /// The parser's message.
        message: String,
    },
    /// A plugin type this loader does not support.
    #[error("{at}: unsupported {tag} type '{plugin}' (supported: {supported})")]
    UnknownPlugin {
        /// Where.
        at: SourceLocation,
        /// Element kind (`shape`, `bsdf`, ...).
        tag: String,
        /// The plugin name.
        plugin: String,
        /// The supported names.
        supported: String,
    },
    /// Any other content error.
    #[error("{at}: {message}")]
    Invalid {
        /// Where.
        at: SourceLocation,
        /// What was wrong and what was expected.
        message: String,
    },
    /// A referenced mesh or texture file failed to load.
    #[error("{at}: cannot load '{path}': {message}")]
    Asset {
        /// Where it was referenced.
        at: SourceLocation,
        /// The asset path.
        path: PathBuf,
        /// Cause.
        message: String,
    },
}
