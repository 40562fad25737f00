//! The one error of `lscd`'s commands, carrying its exit status: bad input (2), the bus cannot be
//! used (3) or a failure (1).

/// Why a command of `lscd` did not succeed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    /// Bad input: the message names the field, the value and what is allowed (exit status 2).
    #[error("{0}")]
    BadInput(String),
    /// Anything else, including a run stopped by the stability guard (exit status 1).
    #[error("{0}")]
    Failed(String),
    /// The iceoryx2 bus cannot be used: permission denied (a directory or segment of another
    /// user), a damaged segment, or no node within the timeout (exit status 3, as `lsc`'s
    /// "cannot reach").
    #[error("{0}")]
    Unreachable(String),
}

impl From<lsc_shared::bus::BusError> for CommandError {
    fn from(e: lsc_shared::bus::BusError) -> Self {
        match e {
            lsc_shared::bus::BusError::BadDomain(m) => Self::BadInput(m),
            e if e.is_unreachable() => Self::Unreachable(e.to_string()),
            e => Self::Failed(e.to_string()),
        }
    }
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
            Self::Unreachable(_) => 3,
        }
    }
}
