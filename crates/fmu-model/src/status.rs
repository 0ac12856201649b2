//! The status of a call and the error a refused call carries, the same in every FMI
//! version (`fmi2Status`, `fmi3Status`: OK, Warning, Discard, Error, Fatal), each layer
//! mapping them to its C enum.

/// Status of a call (without FMI 2.0's `fmi2Pending`: no asynchronous steps).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

impl Status {
    /// The log category a message of this status goes to.
    pub fn category(self) -> &'static str {
        match self {
            Status::Ok => "logEvents",
            Status::Warning => "logStatusWarning",
            Status::Discard => "logStatusDiscard",
            Status::Error | Status::Fatal => "logStatusError",
        }
    }
}

/// A failed call: its status and the message logged for it.
#[derive(Clone, Debug, PartialEq)]
pub struct FmiError {
    pub status: Status,
    pub message: String,
}

impl FmiError {
    pub fn error(message: impl Into<String>) -> Self {
        Self {
            status: Status::Error,
            message: message.into(),
        }
    }
}

pub type FmiResult<T> = Result<T, FmiError>;
