//! The core's one error type. The bindings map each variant to a Python exception.

use std::fmt;

/// What can go wrong in a core call. Every check on caller input returns one of these;
/// the core never panics on user data.
#[derive(Debug, Clone, PartialEq)]
pub enum CoreError {
    /// A parameter is outside its domain: (name, what was expected, what was given).
    InvalidParameter {
        name: &'static str,
        expected: String,
        got: String,
    },
    /// An input array does not have the shape or extent the call needs.
    Shape(String),
    /// Building a thread pool failed.
    Threads(String),
}

impl CoreError {
    pub fn invalid(
        name: &'static str,
        expected: impl Into<String>,
        got: impl fmt::Display,
    ) -> Self {
        CoreError::InvalidParameter {
            name,
            expected: expected.into(),
            got: got.to_string(),
        }
    }
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoreError::InvalidParameter {
                name,
                expected,
                got,
            } => write!(f, "{name} must be {expected}, got {got}"),
            CoreError::Shape(msg) => write!(f, "{msg}"),
            CoreError::Threads(msg) => write!(f, "could not build a thread pool: {msg}"),
        }
    }
}

impl std::error::Error for CoreError {}

pub type Result<T> = std::result::Result<T, CoreError>;
