//! Seed 001's spiral soft pneumatic actuator (SoftER ejector): spiral centrelines, the
//! three-strip section and the quasi-static moment balance along the arc
//! (../shared/SEED-MODELS.md, "Seed 001").
//!
//! Work in progress (issue 16): [`geometry`] (Archimedes, logarithmic and golden centrelines,
//! curvature and arc length in closed form), [`section`] (the section, the Yeoh nominal
//! stress in cancellation-free form, the section moment and its root, generic over f32/f64)
//! and [`statics`] (the shape along the arc, the unwinding, the tip, the pressure for a target
//! unwinding) are the CPU reference of the quasi-static analysis without gravity. Still to
//! come: gravity, the dynamic rod with contact (impact force, time to impact), the scene
//! section, the registry line, the kernels and the output columns.

pub mod geometry;
pub mod section;
pub mod statics;
