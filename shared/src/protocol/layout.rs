//! The byte layout of every payload type, as other clients must match it: compile-time
//! assertions pin sizes, alignments and offsets in the build, and [`layouts`] lists them for
//! the test that checks `docs/protocol.md` against the Rust types (so neither can drift).
//!
//! StatusFrame's size is left to that test, not to an assertion: fields are appended at its end
//! (with a protocol version bump), which must fail a test naming the table to update, not the
//! build of everybody.

use super::{
    ControlReply, ControlRequest, ErrorTarget, EventFrame, FieldsHeader, FrameHeader, GrainsHeader,
    ParticlesHeader, StatusFrame, TEXT_FIELDS, Text,
};
use std::mem::{align_of, offset_of, size_of};

/// Layout of one payload type: its iceoryx2 type name, size and alignment (bytes) and its
/// fields (name, offset, size in bytes) in declaration order.
#[derive(Debug, Clone, PartialEq)]
pub struct TypeLayout {
    /// Rust name of the type.
    pub name: &'static str,
    /// The iceoryx2 type name a peer must declare.
    pub type_name: &'static str,
    /// Size, bytes.
    pub size: usize,
    /// Alignment, bytes.
    pub alignment: usize,
    /// Fields: name, offset and size, bytes.
    pub fields: Vec<(&'static str, usize, usize)>,
}

/// Name, offset and size of each named field of `$t` (sizes from a default value).
macro_rules! fields {
    ($t:ty { $($f:ident),* $(,)? }) => {{
        let value = <$t>::default();
        vec![$((stringify!($f), offset_of!($t, $f), std::mem::size_of_val(&value.$f))),*]
    }};
}

/// The [`TypeLayout`] of `$t` with the listed fields.
macro_rules! layout {
    ($t:ident { $($f:ident),* $(,)? }) => {
        TypeLayout {
            name: stringify!($t),
            // SAFETY: type_name only reads the name given by the derive; the layout it vouches
            // for is what this module asserts and the protocol test checks.
            type_name: unsafe { <$t as iceoryx2::prelude::ZeroCopySend>::type_name() },
            size: size_of::<$t>(),
            alignment: align_of::<$t>(),
            fields: fields!($t { $($f),* }),
        }
    };
}

/// Every payload type and header of the protocol, as [`TypeLayout`]s.
pub fn layouts() -> Vec<TypeLayout> {
    vec![
        layout!(FrameHeader {
            magic,
            version,
            seq,
            step,
            sim_time_s
        }),
        TypeLayout {
            name: "Text",
            // SAFETY: as in layout!.
            type_name: unsafe { <Text as iceoryx2::prelude::ZeroCopySend>::type_name() },
            size: size_of::<Text>(),
            alignment: align_of::<Text>(),
            fields: TEXT_FIELDS.to_vec(),
        },
        layout!(ErrorTarget {
            catalogue_index,
            reserved,
            target,
            current,
            projected_wall_s
        }),
        layout!(StatusFrame {
            header,
            state,
            pid,
            threads,
            recording,
            dt_s,
            end_time_s,
            steps_per_second,
            eta_s,
            kinetic_energy_j,
            max_overlap_fraction,
            contacts,
            spheres,
            grains,
            wall_velocity_m_s,
            target_wall_velocity_m_s,
            averaging_from_s,
            averaged_time_s,
            averaging_samples,
            theta_x_band_rad,
            theta_x_band_error_rad,
            packing_fraction_band,
            packing_fraction_band_error,
            friction_coefficient_band,
            friction_coefficient_band_error,
            status_rate_hz,
            fields_rate_hz,
            particles_rate_hz,
            record_particles_rate_hz,
            record_fields_rate_hz,
            checkpoint_every_s,
            last_checkpoint_step,
            events,
            scene,
            error_targets,
            error_target_count,
            steady_state,
            steady_state_drift,
            started_unix_s,
            rate_window_s,
            cpu_cores,
            memory_bytes,
            process_threads,
            reserved_process,
            recording_bytes,
            free_disk_bytes,
            last_checkpoint_unix_s,
            recording_path,
            checkpoint_path,
            log_path,
        }),
        layout!(EventFrame {
            header,
            kind,
            reserved,
            value,
            previous,
            text
        }),
        layout!(FieldsHeader {
            header,
            ny,
            nz,
            samples,
            complete_batches,
            window_from_s,
            averaged_time_s,
            x_length_m
        }),
        layout!(ParticlesHeader {
            header,
            total,
            count,
            stride,
            floats_per_particle
        }),
        layout!(GrainsHeader {
            header,
            total,
            grain_count,
            sphere_count,
            stride,
            floats_per_grain,
            floats_per_sphere,
            reserved
        }),
        layout!(ControlRequest {
            magic,
            version,
            id,
            command,
            reserved,
            value,
            count
        }),
        layout!(ControlReply {
            header,
            code,
            state,
            value,
            message
        }),
    ]
}

// The layouts any other client must match (docs/protocol.md), checked in every build.
const _: () = {
    assert!(size_of::<FrameHeader>() == 32 && align_of::<FrameHeader>() == 8);
    assert!(offset_of!(FrameHeader, seq) == 8 && offset_of!(FrameHeader, sim_time_s) == 24);
    assert!(size_of::<Text>() == 244 && align_of::<Text>() == 4);
    assert!(size_of::<ErrorTarget>() == 32 && align_of::<ErrorTarget>() == 8);
    assert!(size_of::<EventFrame>() == 304 && align_of::<EventFrame>() == 8);
    assert!(offset_of!(EventFrame, kind) == 32 && offset_of!(EventFrame, text) == 56);
    assert!(size_of::<FieldsHeader>() == 80 && align_of::<FieldsHeader>() == 8);
    assert!(offset_of!(FieldsHeader, ny) == 32 && offset_of!(FieldsHeader, x_length_m) == 72);
    assert!(size_of::<ParticlesHeader>() == 56 && align_of::<ParticlesHeader>() == 8);
    assert!(offset_of!(ParticlesHeader, stride) == 48);
    assert!(size_of::<GrainsHeader>() == 64 && align_of::<GrainsHeader>() == 8);
    assert!(offset_of!(GrainsHeader, grain_count) == 40);
    assert!(offset_of!(GrainsHeader, floats_per_sphere) == 56);
    assert!(size_of::<ControlRequest>() == 40 && align_of::<ControlRequest>() == 8);
    assert!(offset_of!(ControlRequest, command) == 16 && offset_of!(ControlRequest, count) == 32);
    assert!(size_of::<ControlReply>() == 296 && align_of::<ControlReply>() == 8);
    assert!(offset_of!(ControlReply, code) == 32 && offset_of!(ControlReply, message) == 48);
    // StatusFrame: alignment and the offsets of its fields (appending keeps them).
    assert!(align_of::<StatusFrame>() == 8);
    assert!(offset_of!(StatusFrame, state) == 32 && offset_of!(StatusFrame, dt_s) == 48);
    assert!(offset_of!(StatusFrame, contacts) == 96 && offset_of!(StatusFrame, events) == 264);
    assert!(offset_of!(StatusFrame, scene) == 272 && offset_of!(StatusFrame, error_targets) == 520);
    assert!(offset_of!(StatusFrame, error_target_count) == 648);
    assert!(offset_of!(StatusFrame, steady_state_drift) == 656);
};
