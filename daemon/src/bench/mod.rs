//! Benchmarks (`lscd bench`): engine throughput on the anchor scenes and presets
//! (`throughput`), and the cost of the daemon's live services and recording (`overhead`).

pub mod overhead;
pub mod throughput;

pub use throughput::{
    BenchReport, SEGMENTS, ScalingReport, preset_bench_scene, run_scaling, run_scene_bench,
};
