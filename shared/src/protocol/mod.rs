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
//! - `lsc/N/grains` — `[f32]` with a [`GrainsHeader`], the same grains with their subspheres
//!   (axes, θx, centres, radii, velocities), built only while someone subscribes;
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
//! limits) and `services` (the iceoryx2 settings); [`crate::nullable`] is the serde helper for NaN;
//! [`layout`] pins the byte layout that `docs/protocol.md` writes down for other clients. The
//! protocol depends on no other module of this crate.

/// The wire API of a fieldless protocol enum, from its strum derives so that the variants are
/// listed once, in the enum: `ALL` (strum's `VariantArray`, declaration order), `code` (the
/// `#[repr(u32)]` discriminant, 0, 1, 2, … in declaration order), `from_code` (strum's
/// `FromRepr`) and `name` (strum's `IntoStaticStr`, the spelling printed, logged and tested).
macro_rules! wire_codes {
    ($ty:ident, $what:literal) => {
        impl $ty {
            #[doc = concat!("Every ", $what, ", in code order.")]
            pub const ALL: [$ty; <$ty as strum::VariantArray>::VARIANTS.len()] = {
                let variants = <$ty as strum::VariantArray>::VARIANTS;
                let mut all = [variants[0]; <$ty as strum::VariantArray>::VARIANTS.len()];
                let mut i = 0;
                while i < all.len() {
                    all[i] = variants[i];
                    i += 1;
                }
                all
            };

            /// The wire code.
            pub fn code(self) -> u32 {
                self as u32
            }

            #[doc = concat!("The ", $what, " of a wire code.")]
            pub fn from_code(code: u32) -> Option<Self> {
                Self::from_repr(code)
            }

            #[doc = concat!("The name of the ", $what, ", as printed and logged.")]
            pub fn name(self) -> &'static str {
                self.into()
            }
        }
    };
}

mod control;
mod events;
mod header;
pub mod layout;
mod names;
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

    #[test]
    fn names_are_the_spellings_printed_and_recorded() {
        assert_eq!(
            RunState::ALL.map(RunState::name),
            [
                "filling", "running", "paused", "halted", "finished", "stopping"
            ]
        );
        assert_eq!(RunState::Halted.to_string(), "halted");
        for s in RunState::ALL {
            assert_eq!(serde_json::to_value(s).ok(), Some(s.name().into()));
        }
        assert_eq!(
            EventKind::ALL.map(EventKind::name),
            [
                "started",
                "walls_started",
                "paused",
                "resumed",
                "stepped",
                "wall_velocity",
                "averaging_window",
                "rate",
                "end_time",
                "checkpoint",
                "warning",
                "guard_tripped",
                "finished",
                "stopping",
                "time_step",
            ]
        );
        for k in EventKind::ALL {
            assert_eq!(serde_json::to_value(k).ok(), Some(k.name().into()));
        }
        assert_eq!(
            Command::ALL.map(Command::name),
            [
                "pause",
                "resume",
                "step",
                "set wall-velocity",
                "set averaging-from",
                "set publish-rate",
                "set record-particles-rate",
                "set end-time",
                "set checkpoint-every",
                "checkpoint",
                "stop",
                "set record-fields-rate",
                "rewind",
            ]
        );
        assert_eq!(
            ReplyCode::ALL.map(ReplyCode::name),
            [
                "ok",
                "invalid value",
                "not allowed",
                "unknown command",
                "version mismatch",
                "failed",
                "bad magic",
            ]
        );
        let streams = [1, 2, 3, 4, 5, 6].map(|id| Stream::from_id(id).map(Stream::name));
        assert_eq!(
            streams,
            [
                Some("status"),
                Some("fields"),
                Some("particles"),
                Some("events"),
                Some("grains"),
                None
            ]
        );
        assert_eq!(Stream::from_id(0), None);
    }
}
