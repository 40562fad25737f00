//! The closed form of [`super`] for a cap of a multisphere body against the grid's y and z
//! planes, node by node of a block of cells: what one grid plane contributes (its line with the
//! cap's own plane, the chords the two make on each other's discs, the node where it is the only
//! grid plane that cuts) is made once per grid line ([`GridLine`]), so a node where both grid
//! planes cut costs three angles instead of nine. The values are those of [`CutBall::volume`]
//! bit for bit: the same steps in the same order.

use super::{Boundary, Chord, CutBall, Degenerate, MARGIN, PairLine};
use crate::math::atan2;
use std::f64::consts::PI;

impl CutBall {
    /// Whether the grid-line path ([`Self::grid_line`], [`Self::grid_node_volume`]) serves this
    /// preparation: three normals, the second and third the grid's y and z, none parallel to
    /// another.
    pub(crate) fn serves_grid_lines(&self) -> bool {
        self.grid_lines
    }

    /// See [`Self::serves_grid_lines`] (made once, in [`Self::new`]).
    pub(super) fn grid_lines_serve(&self) -> bool {
        self.count == 3
            && self.normals[1] == [0.0, 1.0, 0.0]
            && self.normals[2] == [0.0, 0.0, 1.0]
            && self.pairs.iter().all(|p| p.sin2 > 0.0)
            && self
                .faces
                .iter()
                .all(|f| f.lines.iter().all(|l| l.amplitude > 0.0))
            && self.normals[0].iter().all(|v| v.is_finite())
    }

    /// What the grid plane `axis` (1: y, 2: z) at `offset` from the centre (m) contributes to
    /// every node value of a ball of `radius` (m) whose own plane (the first) is at `own` (m),
    /// made once for all the nodes on that grid line: for a preparation that
    /// [`Self::serves_grid_lines`].
    pub(crate) fn grid_line(&self, radius: f64, own: f64, axis: usize, offset: f64) -> GridLine {
        let d_own = own / radius;
        let d_line = offset / radius;
        let mut d = [d_own, 0.0, 0.0];
        d[axis] = d_line;
        let rho2 = 1.0 - d_line * d_line;
        let own_rho2 = 1.0 - d_own * d_own;
        let (corners, turning) = match self.pair_line(axis - 1, d) {
            Ok(Some(line)) => (Ok(Some(line)), line.angle()),
            other => (other, 0.0),
        };
        // The line's half-length inside the ball is half the chord on either disc.
        let chord = |rho2: f64, delta: f64| match corners {
            Ok(line) => Chord::on_line(delta, line.map_or(0.0, |l| l.half)),
            Err(Degenerate) => Chord::new(rho2, delta),
        };
        let on_own_face = chord(own_rho2, self.faces[0].delta(axis - 1, d_line, d_own));
        let own_on_face = chord(rho2, self.faces[axis].delta(0, d_own, d_line));
        // The node where this is the only grid plane that cuts: both ends of the line bound Ω
        // and each face is cut by one line (the general formula's steps, in its order).
        let cuts = |dk: f64| dk > -1.0 + 1e-9 && dk < 1.0 - 1e-9;
        let alone = match corners {
            Ok(line) if cuts(d_own) && cuts(d_line) && radius > 0.0 => {
                let mut boundary = Boundary::default();
                if line.is_some() {
                    boundary.corners(2, || turning);
                }
                boundary.face(d_own, on_own_face.face(own_rho2));
                boundary.face(d_line, own_on_face.face(rho2));
                Some(boundary.volume(0) * radius * radius * radius)
            }
            _ => None,
        };
        GridLine {
            offset,
            d: d_line,
            corners,
            turning,
            on_own_face,
            own_on_face,
            rho2,
            alone,
        }
    }

    /// [`Self::volume`] (m³) of the ball of `radius` (m) at the node where its own plane at `own`
    /// (m) meets the grid lines `y` and `z` (from [`Self::grid_line`] with this radius and
    /// plane; `None` for a grid plane that does not cut), bit for bit: only the angle where the
    /// two grid planes meet and the chords they make on each other's discs are new at a node.
    pub(crate) fn grid_node_volume(
        &self,
        radius: f64,
        own: f64,
        y: Option<&GridLine>,
        z: Option<&GridLine>,
    ) -> Option<f64> {
        match (y, z) {
            (Some(line), None) | (None, Some(line)) => {
                if let Some(volume) = line.alone {
                    return Some(volume);
                }
            }
            (Some(yl), Some(zl)) => {
                if let Some(volume) = self.corner_node_volume(radius, own, yl, zl) {
                    return volume;
                }
            }
            (None, None) => {}
        }
        self.grid_node_in_general(radius, own, y, z)
    }

    /// [`Self::grid_node_volume`] at a node where both grid planes, and the own plane, cut the
    /// ball (`None` otherwise): the general formula's steps in its order, with the grid planes'
    /// directions put in (the kept tests of the lines' corners are their coordinates).
    fn corner_node_volume(
        &self,
        radius: f64,
        own: f64,
        yl: &GridLine,
        zl: &GridLine,
    ) -> Option<Option<f64>> {
        let d_own = own / radius;
        let cuts = |dk: f64| dk > -1.0 + 1e-9 && dk < 1.0 - 1e-9;
        if !(cuts(d_own) && cuts(yl.d) && cuts(zl.d) && radius > 0.0) {
            return None;
        }
        let (d1, d2) = (yl.d, zl.d);
        // Ends of a line kept by the grid plane through `at` along `axis`: its coordinate.
        let kept = |line: &PairLine, axis: usize, at: f64| {
            let mut kept = 0;
            for corner in line.corners {
                let margin = corner[axis] - at;
                if margin.abs() < MARGIN {
                    return None;
                }
                kept += usize::from(margin >= 0.0);
            }
            Some(kept)
        };
        let mut boundary = Boundary::default();
        for (line, axis, at) in [(yl, 2, d2), (zl, 1, d1)] {
            match line.corners {
                Err(Degenerate) => return Some(None),
                Ok(Some(corners)) => match kept(&corners, axis, at) {
                    Some(k) => boundary.corners(k, || line.turning),
                    None => return Some(None),
                },
                Ok(None) => {}
            }
        }
        // The line of the grid planes: along x through (d1, d2).
        let disc = 1.0 - (d1 * d1 + d2 * d2);
        if disc.abs() < MARGIN {
            return Some(None);
        }
        // Half the line's length inside the ball, and of the chord it makes on both grid discs.
        let half = if disc > 0.0 { disc.sqrt() } else { 0.0 };
        if disc > 0.0 {
            let n = self.normals[0];
            let mut ends = 0;
            for x in [-half, half] {
                let margin = n[0] * x + n[1] * d1 + n[2] * d2 - d_own;
                if margin.abs() < MARGIN {
                    return Some(None);
                }
                ends += usize::from(margin >= 0.0);
            }
            boundary.corners(ends, || atan2(half, 0.0 - d1 * d2));
        }
        let Some(triple) = self.triple([true; 3], [d_own, d1, d2]) else {
            return Some(None);
        };
        let own_rho2 = 1.0 - d_own * d_own;
        let on_own = [Some(yl.on_own_face), Some(zl.on_own_face)];
        boundary.face(d_own, self.faces[0].shape(own_rho2, on_own));
        for (j, line, d_line, d_other) in [(1, yl, d1, d2), (2, zl, d2, d1)] {
            let across = Chord::on_line(self.faces[j].delta(1, d_other, d_line), half);
            boundary.face(
                d_line,
                self.faces[j].shape(line.rho2, [Some(line.own_on_face), Some(across)]),
            );
        }
        Some(Some(boundary.volume(triple) * radius * radius * radius))
    }

    /// [`Self::grid_node_volume`] by the general formula, for any grid planes present.
    fn grid_node_in_general(
        &self,
        radius: f64,
        own: f64,
        y: Option<&GridLine>,
        z: Option<&GridLine>,
    ) -> Option<f64> {
        let mut offsets = [own, -2.0 * radius, -2.0 * radius];
        for (k, line) in [(1, y), (2, z)] {
            if let Some(l) = line {
                offsets[k] = l.offset;
            }
        }
        let miss = GridLine::MISSING;
        let (yl, zl) = (y.unwrap_or(&miss), z.unwrap_or(&miss));
        let d_own = own / radius;
        if !d_own.is_finite() || radius.is_nan() || radius <= 0.0 {
            return None;
        }
        let d = [d_own, yl.d, zl.d];
        if d.iter().any(|&dk| dk >= 1.0 - 1e-9) {
            return Some(0.0);
        }
        let present = d.map(|dk| dk > -1.0 + 1e-9);
        if !present[0] {
            return self.volume(radius, &offsets);
        }
        let mut boundary = Boundary::default();
        for (k, line) in [(0, yl), (1, zl)] {
            if !present[k + 1] {
                continue;
            }
            if let Some(corners) = line.corners.ok()? {
                let kept = self.kept_ends(&corners, 2 - k, present, d)?;
                boundary.corners(kept, || line.turning);
            }
        }
        // Half the grid planes' line inside the ball (and of its chords on their discs).
        let mut across_half = 0.0;
        if present[1]
            && present[2]
            && let Some(line) = self.pair_line(2, d).ok()?
        {
            across_half = line.half;
            let kept = self.kept_ends(&line, 0, present, d)?;
            boundary.corners(kept, || line.angle());
        }
        let triple = self.triple(present, d)?;
        let own_rho2 = 1.0 - d_own * d_own;
        let on_own = [
            present[1].then_some(yl.on_own_face),
            present[2].then_some(zl.on_own_face),
        ];
        boundary.face(d_own, self.faces[0].shape(own_rho2, on_own));
        for (j, line, other) in [(1, yl, 2), (2, zl, 1)] {
            if !present[j] {
                continue;
            }
            let across = present[other]
                .then(|| Chord::on_line(self.faces[j].delta(1, d[other], d[j]), across_half));
            boundary.face(
                d[j],
                self.faces[j].shape(line.rho2, [Some(line.own_on_face), across]),
            );
        }
        Some(boundary.volume(triple) * radius * radius * radius)
    }
}

/// What one grid plane contributes to the node values of a cap ([`CutBall::grid_line`]): its
/// line with the cap's own plane and the chords the two make on each other's discs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GridLine {
    /// Offset of the grid plane from the centre, m.
    offset: f64,
    /// The same in radii.
    d: f64,
    /// Where its line with the own plane pierces the sphere (`Err` near tangent).
    corners: Result<Option<PairLine>, Degenerate>,
    /// The turning angle at those corners, rad (0 when there are none).
    turning: f64,
    /// Its line on the own plane's disc.
    on_own_face: Chord,
    /// The own plane's line on its disc.
    own_on_face: Chord,
    /// Radius² of its disc, in radii².
    rho2: f64,
    /// The volume (m³) at a node where this is the only grid plane that cuts, when it and the
    /// own plane both cut the ball and nothing is near degenerate (else the node is made in
    /// full).
    alone: Option<f64>,
}

impl GridLine {
    /// A grid plane that does not cut.
    const MISSING: GridLine = GridLine {
        offset: f64::NEG_INFINITY,
        d: -2.0,
        corners: Ok(None),
        turning: 0.0,
        on_own_face: Chord {
            delta: -2.0,
            half: 0.0,
            angle: PI,
        },
        own_on_face: Chord {
            delta: -2.0,
            half: 0.0,
            angle: PI,
        },
        rho2: 0.0,
        alone: None,
    };
}
