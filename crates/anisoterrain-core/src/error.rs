//! The core's one error type. The bindings map each variant to a Python exception.

use std::fmt;

use crate::mpd2d::NodeKind;

/// What can go wrong in a core call. Every check on caller input returns one of these;
/// the core never panics on user data.
#[derive(Debug, Clone, PartialEq)]
pub enum CoreError {
    /// A parameter is outside its domain.
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// What it must be ("finite and > 0").
        expected: String,
        /// The value given.
        got: String,
    },
    /// A deviation of a displacement table is outside its domain.
    InvalidLevel {
        /// The level, counted from 0 at the coarsest.
        level: usize,
        /// The kind of node it displaces (2D nets), or `None` for a 1D process.
        kind: Option<NodeKind>,
        /// What it must be.
        expected: String,
        /// The value given.
        got: String,
    },
    /// An input array does not have the shape or extent the call needs.
    Shape(String),
    /// Building a thread pool failed.
    Threads(String),
}

impl CoreError {
    /// An [`CoreError::InvalidParameter`]: "`name` must be `expected`, got `got`".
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
            } => {
                write!(f, "{name} must be {expected}, got {got}")
            }
            CoreError::InvalidLevel {
                level,
                kind,
                expected,
                got,
            } => {
                write!(
                    f,
                    "the displacement deviation of level {level} (0 = coarsest)"
                )?;
                if let Some(kind) = kind {
                    write!(f, " for {} nodes", kind.name())?;
                }
                write!(f, " must be {expected}, got {got}")
            }
            CoreError::Shape(msg) => write!(f, "{msg}"),
            CoreError::Threads(msg) => write!(f, "could not build a thread pool: {msg}"),
        }
    }
}

impl std::error::Error for CoreError {}

/// The core's result type.
pub type Result<T> = std::result::Result<T, CoreError>;
