//! The live protocol between `lscd` and its clients over iceoryx2 shared memory: service names,
//! payload types (`#[repr(C)]`, each with a versioned header) and the service settings, defined
//! once here so that the daemon (which creates the services) and every client (which opens them)
//! agree bit for bit.
//!
//! Per daemon name N there are:
//! - `lsc/N/status` — [`StatusFrame`], latest wins, a late subscriber gets the last one;
//! - `lsc/N/fields` — `[f32]` with a [`FieldsHeader`], the running averages on the y–z grid laid
//!   out by `fields::FieldsLayout` next to the catalogue of quantities;
//! - `lsc/N/particles` — `[f32]` with a [`ParticlesHeader`], positions and orientations, thinned;
//! - `lsc/N/events` — [`EventFrame`], with a history so a late subscriber sees recent events;
//! - `lsc/N/control` — request-response, [`ControlRequest`] → [`ControlReply`];
//! - `lsc/N/notify` — an event service the daemon notifies after each publication (the id says
//!   which stream), so clients can wait instead of polling; its dead-notifier event tells them
//!   the daemon died.
//!
//! Every service carries the attribute [`PROTOCOL_ATTRIBUTE`] = [`PROTOCOL_VERSION`]; a client of
//! another version reads it (see [`protocol_mismatch`]) and says so instead of reading garbage.
//! Every frame header carries [`MAGIC`] and the version too.
//!
//! The items live in modules by topic and are all re-exported here: `names` (daemon and service
//! names, stream ids), `header` (frame header, version, errors), `text` (fixed-size text),
//! `status`, `events`, `slices` (fields and particles headers), `control` (requests, replies,
//! limits) and `services` (the iceoryx2 settings); [`nullable`] is the serde helper for NaN. The
//! protocol depends on no other module of this crate.

/// `ALL` (every variant, in wire-code order), `code` and `from_code` of a fieldless enum whose
/// discriminants are 0, 1, 2, … in declaration order: the one way the protocol's enums travel.
macro_rules! wire_codes {
    ($ty:ident, $what:literal: $($v:ident),+ $(,)?) => {
        impl $ty {
            #[doc = concat!("Every ", $what, ", in code order.")]
            pub const ALL: [$ty; [$(stringify!($v)),+].len()] = [$(Self::$v),+];

            /// The wire code.
            pub fn code(self) -> u32 {
                self as u32
            }

            #[doc = concat!("The ", $what, " of a wire code.")]
            pub fn from_code(code: u32) -> Option<Self> {
                Self::ALL.get(code as usize).copied()
            }
        }
    };
}

mod control;
mod events;
mod header;
mod names;
pub mod nullable;
mod services;
mod slices;
mod status;
mod text;

pub use control::*;
pub use events::*;
pub use header::*;
pub use names::*;
pub use services::*;
pub use slices::*;
pub use status::*;
pub use text::*;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip() {
        for s in RunState::ALL {
            assert_eq!(RunState::from_code(s.code()), Some(s));
        }
        for k in EventKind::ALL {
            assert_eq!(EventKind::from_code(k.code()), Some(k));
        }
        for c in Command::ALL {
            assert_eq!(Command::from_code(c.code()), Some(c));
        }
        for r in ReplyCode::ALL {
            assert_eq!(ReplyCode::from_code(r.code()), Some(r));
        }
        assert_eq!(Command::from_code(99), None);
    }
}
