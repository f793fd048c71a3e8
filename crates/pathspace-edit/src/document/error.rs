//! Problems with a document, located by JSON path (or line and column for JSON syntax).

use std::fmt;
use std::path::PathBuf;

/// Where a problem is: a JSON path, or a line and column for syntax errors.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// A JSON path like `edits[1].transform.translate`.
    Path(String),
    /// Line and column (1-based).
    LineCol(usize, usize),
}

/// A problem with an edit document.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct EditError {
    /// The file, when read from one.
    pub file: Option<PathBuf>,
    /// Where in it.
    pub location: Location,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for EditError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}", file.display())?;
            match &self.location {
                Location::LineCol(l, c) => write!(f, ":{l}:{c}: ")?,
                Location::Path(p) => write!(f, ": {p}: ")?,
            }
        } else {
            match &self.location {
                Location::LineCol(l, c) => write!(f, "line {l}, column {c}: ")?,
                Location::Path(p) => write!(f, "{p}: ")?,
            }
        }
        write!(f, "{}", self.message)
    }
}

pub(crate) type Result<T> = std::result::Result<T, EditError>;

/// An error at JSON path `path` (the whole document when empty).
pub(crate) fn err<T>(path: &str, message: impl Into<String>) -> Result<T> {
    Err(EditError {
        file: None,
        location: Location::Path(if path.is_empty() {
            "(document)".into()
        } else {
            path.into()
        }),
        message: message.into(),
    })
}
