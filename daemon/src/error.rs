//! The one error of `lscd`'s commands, carrying its exit status: bad input (2) or a failure (1).

/// Why a command of `lscd` did not succeed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    /// Bad input: the message names the field, the value and what is allowed (exit status 2).
    #[error("{0}")]
    BadInput(String),
    /// Anything else, including a run stopped by the stability guard (exit status 1).
    #[error("{0}")]
    Failed(String),
}

impl CommandError {
    /// Bad input with this message.
    pub fn bad_input(message: impl Into<String>) -> Self {
        Self::BadInput(message.into())
    }

    /// A failure with this message.
    pub fn failed(message: impl Into<String>) -> Self {
        Self::Failed(message.into())
    }

    /// The process exit status this error ends `lscd` with.
    pub fn exit_status(&self) -> u8 {
        match self {
            Self::BadInput(_) => 2,
            Self::Failed(_) => 1,
        }
    }
}
