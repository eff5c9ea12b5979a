//! softsweep: design-space sweeps of soft robots and soft actuators on CPU and GPU.
//!
//! Layers, each using only those before it (checked by tests/architecture.rs): [`real`],
//! [`rng`], [`error`] -> [`ode`] (integrators, tableaus, dense output, events) -> [`output`] (typed
//! table cells, CSV/JSON/PNG writers) -> [`gpu`] (wgpu context, kernel specialisation,
//! layouts, pipeline cache, dispatch) -> [`scene`] (the scene envelope: axes, outputs, run
//! options) -> [`model`] (the [`model::Model`] contract) -> [`backend`] (CPU or GPU, chosen
//! once) -> [`models`] (the robot of seed 000, the FREE wrap-angle model, and the registry)
//! -> [`sweep`] (the engine: chunks, resume, shards, merge, failure policy, sinks) ->
//! [`studies`] (refine, robust, bench) -> [`fit`] (bench-data fits) -> [`cli`] (one file per
//! command; `main` only prints errors and sets the exit code).
#![warn(missing_docs)]

pub mod real;
pub mod rng;
pub mod error;
pub mod interrupt;
pub mod ode;
pub mod output;
pub mod gpu;
pub mod scene;
pub mod model;
pub mod backend;
pub mod models;
pub mod sweep;
pub mod studies;
pub mod fit;
pub mod cli;
