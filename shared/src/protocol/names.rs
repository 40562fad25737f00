//! Daemon names and the service names derived from them: what may be a daemon name (it becomes
//! part of service and file names), `lsc/N/...` for each service, and the ids of the streams.

use std::fmt;

/// Longest daemon name, bytes.
pub const MAX_DAEMON_NAME: usize = 64;

/// A daemon name that is not allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct NameError {
    /// The name given.
    pub name: String,
}

impl fmt::Display for NameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "daemon name = {}: allowed 1 to {MAX_DAEMON_NAME} characters of A–Z, a–z, 0–9, '.', '_', '-'",
            crate::format::echoed(&self.name)
        )
    }
}

impl std::error::Error for NameError {}

/// Check a daemon name: 1–64 characters of letters, digits, `.`, `_`, `-` (it becomes part of
/// service and file names).
pub fn validate_daemon_name(name: &str) -> Result<(), NameError> {
    let ok = !name.is_empty()
        && name.len() <= MAX_DAEMON_NAME
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'.' || b == b'_' || b == b'-');
    if ok {
        Ok(())
    } else {
        Err(NameError {
            name: name.to_string(),
        })
    }
}

/// A daemon name derived from a scene name: invalid characters become `-`, cut to the maximum.
pub fn daemon_name_for_scene(scene: &str) -> String {
    let mut name: String = scene
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '_' || c == '-' {
                c
            } else {
                '-'
            }
        })
        .take(MAX_DAEMON_NAME)
        .collect();
    if name.is_empty() {
        name.push_str("lsc");
    }
    name
}

/// The service names of one daemon.
#[derive(Debug, Clone, PartialEq)]
pub struct ServiceNames {
    /// `lsc/N/status`.
    pub status: String,
    /// `lsc/N/fields`.
    pub fields: String,
    /// `lsc/N/particles`.
    pub particles: String,
    /// `lsc/N/grains`.
    pub grains: String,
    /// `lsc/N/events`.
    pub events: String,
    /// `lsc/N/control`.
    pub control: String,
    /// `lsc/N/notify`.
    pub notify: String,
}

impl ServiceNames {
    /// The names for daemon `daemon` (checked by [`validate_daemon_name`]).
    pub fn new(daemon: &str) -> Result<Self, NameError> {
        validate_daemon_name(daemon)?;
        let n = |s: &str| format!("lsc/{daemon}/{s}");
        Ok(Self {
            status: n("status"),
            fields: n("fields"),
            particles: n("particles"),
            grains: n("grains"),
            events: n("events"),
            control: n("control"),
            notify: n("notify"),
        })
    }
}

/// The daemon name in a status service name `lsc/N/status`, if it is one.
pub fn daemon_of_status_service(service: &str) -> Option<&str> {
    let rest = service.strip_prefix("lsc/")?;
    let name = rest.strip_suffix("/status")?;
    validate_daemon_name(name).ok().map(|_| name)
}

/// Ids of the notifications on `lsc/N/notify`: which stream has a new sample.
#[repr(usize)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, strum::FromRepr, strum::IntoStaticStr)]
#[strum(serialize_all = "lowercase")]
pub enum Stream {
    /// A new [`StatusFrame`](super::StatusFrame).
    Status = 1,
    /// New fields.
    Fields = 2,
    /// New particles.
    Particles = 3,
    /// A new event.
    Events = 4,
    /// New grains (published with the particles, at their rate).
    Grains = 5,
}

impl Stream {
    /// The stream of a notification id.
    pub fn from_id(id: usize) -> Option<Self> {
        Self::from_repr(id)
    }

    /// Lower-case name, as on the command line (`publish-rate fields`).
    pub fn name(self) -> &'static str {
        self.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked_and_parsed_back() {
        let names = ServiceNames::new("demo-1").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(names.status, "lsc/demo-1/status");
        assert_eq!(daemon_of_status_service(&names.status), Some("demo-1"));
        assert_eq!(daemon_of_status_service("lsc/a/b/status"), None);
        assert_eq!(daemon_of_status_service("lsc/demo/fields"), None);
        for bad in ["", "a/b", "a b", &"x".repeat(65)] {
            let e = validate_daemon_name(bad).expect_err(bad);
            assert!(e.to_string().contains("allowed"), "{e}");
        }
        assert_eq!(
            daemon_name_for_scene("paper ar5/overlap"),
            "paper-ar5-overlap"
        );
    }
}
