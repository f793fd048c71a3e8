//! Errors of parsing and compiling patterns: a value with the column, what was found and what
//! was expected.

/// Why a pattern could not be parsed or compiled.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PatternError {
    /// A syntax error.
    #[error("expected {expected} at column {column}, found {found}")]
    Syntax {
        /// 1-based byte column.
        column: usize,
        /// What was there (quoted), or "the end".
        found: String,
        /// What would have been accepted.
        expected: String,
    },
    /// A syntax error whose likely cause is known: what to write instead.
    #[error("{hint} (column {column}, found {found})")]
    Hint {
        /// 1-based byte column.
        column: usize,
        /// What was there.
        found: String,
        /// What was probably meant, with an example of the right spelling.
        hint: String,
    },
    /// A name that the tables do not know.
    #[error("unknown {what} '{name}' at column {column}{}", suggestion(.suggestions))]
    UnknownName {
        /// 1-based byte column.
        column: usize,
        /// "object" or "region".
        what: &'static str,
        /// The name.
        name: String,
        /// Close known names.
        suggestions: Vec<String>,
    },
    /// The compiled automaton would exceed its size limit.
    #[error("the pattern set is too complex: {0}")]
    TooComplex(String),
}

fn suggestion(s: &[String]) -> String {
    if s.is_empty() {
        String::new()
    } else {
        format!(
            " (did you mean {}?)",
            s.iter()
                .map(|n| format!("'{n}'"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

impl PatternError {
    /// A syntax error at byte offset `pos` of `input` where `found` was written and `hint`
    /// says what to write instead.
    pub(crate) fn hint(pos: usize, found: &str, hint: impl Into<String>) -> Self {
        PatternError::Hint {
            column: pos + 1,
            found: found.to_string(),
            hint: hint.into(),
        }
    }

    /// A syntax error at byte offset `pos` of `input`.
    pub(crate) fn syntax(input: &str, pos: usize, expected: impl Into<String>) -> Self {
        let found = match input[pos.min(input.len())..].chars().next() {
            Some(c) => format!("'{c}'"),
            None => "the end of the expression".into(),
        };
        PatternError::Syntax {
            column: pos + 1,
            found,
            expected: expected.into(),
        }
    }
}
