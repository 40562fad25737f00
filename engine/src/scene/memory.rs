//! The memory a scene's engine will need, estimated from the scene alone, and the refusal of a
//! scene above the bound before anything is allocated.

use super::bodies;
use lsc_shared::scene::{Scene, SceneError};

/// Bytes in a GiB.
pub const GIB: f64 = 1024.0 * 1024.0 * 1024.0;
/// Default of `--max-memory`, GiB: 8 GiB holds about 8 million spheres, 200 paper AR-5 cells.
pub const DEFAULT_MAX_MEMORY_GIB: f64 = 8.0;
/// Bytes per sphere the memory estimate assumes: the engine's state, contacts, neighbour list
/// and grid. Measured 570 B at the peak of building paper-ar5-overlap (41 000 spheres, max RSS)
/// and 708 B in `lscd bench` (`bytes/sphere`); the rest is margin for list growth and copies.
pub(crate) const ESTIMATED_BYTES_PER_SPHERE: f64 = 1024.0;

/// Spheres a scene will have once built (explicit, generated, the bodies' and fills'
/// subspheres, the cell's wall spheres), counted in f64 so that no count overflows.
pub(crate) fn estimated_sphere_count(scene: &Scene) -> f64 {
    let subspheres = |shape: &lsc_shared::scene::ShapeSpec| shape.subspheres.max(1) as f64;
    let walls = scene.cell.as_ref().map_or(0.0, |cell| {
        // The counts saturate at usize::MAX for absurd cells; their product is taken in f64.
        let c = bodies::CellWallCounts::of(cell);
        2.0 * c.along_x as f64 * (c.floor_rows as f64 + c.wall_rows as f64)
    });
    scene.spheres.len() as f64
        + scene.generated.iter().map(|g| g.count as f64).sum::<f64>()
        + scene
            .bodies
            .iter()
            .map(|b| subspheres(&b.shape))
            .sum::<f64>()
        + scene
            .fills
            .iter()
            .map(|f| f.count as f64 * subspheres(&f.shape))
            .sum::<f64>()
        + walls
}

/// Estimated memory of the built scene, bytes: [`ESTIMATED_BYTES_PER_SPHERE`] per sphere plus
/// the material pair table.
pub fn estimated_memory_bytes(scene: &Scene) -> f64 {
    let materials = 1.0 + scene.materials.len() as f64;
    estimated_sphere_count(scene) * ESTIMATED_BYTES_PER_SPHERE
        + materials * materials * std::mem::size_of::<crate::physics::PairCoefficients>() as f64
}

/// Refuse a scene whose estimated memory is above `max_bytes`, before anything is allocated
/// (`count = 1e12` tried to allocate 24 TB; `cell.width = 1e12` billions of wall spheres).
pub(crate) fn check_memory(scene: &Scene, max_bytes: f64) -> Result<(), SceneError> {
    let bytes = estimated_memory_bytes(scene);
    if bytes <= max_bytes {
        return Ok(());
    }
    Err(SceneError::new(
        "scene",
        format!(
            "{:.3e} spheres, an estimated {:.3} GiB",
            estimated_sphere_count(scene),
            bytes / GIB
        ),
        format!(
            "a scene of at most {:.3} GiB ({:.0} B a sphere); raise the bound with --max-memory GIB",
            max_bytes / GIB,
            ESTIMATED_BYTES_PER_SPHERE
        ),
    ))
}
