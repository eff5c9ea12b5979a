//! softsweep: design-space sweeps of serially actuated soft robots (seed 000) on CPU and GPU.
//!
//! The pipeline is visible in the modules: [`scene`] (parse + validate) -> [`model`]
//! (equations) -> [`method`] (integrators) -> [`sim`] (one case: cycles, events, objective)
//! -> [`backend`] (cpu via rayon; gpu via wgpu) -> [`output`] (csv, json, png); [`bench`]
//! measures the speed-accuracy trade of all of it.
#![warn(missing_docs)]

pub mod method;
pub mod model;
pub mod real;
pub mod refine;
pub mod robust;
pub mod sim;
pub mod app;
pub mod backend;
pub mod bench;
pub mod error;
pub mod fit;
pub mod output;
pub mod scene;
pub mod stream;
