//! Cross-checks of the engine against an independent DEM code (LAMMPS, `pair_style granular`):
//! the same contact law written in LAMMPS's numbers ([`lammps::PairStyle`]), two-sphere
//! collisions measured the same way in both codes ([`collision`]), and a shear-cell scene
//! written as a LAMMPS data file and input script ([`export`]), and LAMMPS's dumps of it
//! coarse-grained by our engine into our fields files ([`dumps`], rigid bodies posed from their
//! atoms by [`rigid`]).

pub mod arm;
pub mod collision;
pub mod dumps;
pub mod export;
pub mod lammps;
pub mod rigid;
