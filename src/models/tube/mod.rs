//! Seed 002's fibre-wound extending actuator as an incompressible thick tube with a Yeoh wall
//! (Rivlin's inflation, extension and torsion), closed ends, and a taut inextensible helical
//! fibre on the outer surface (../shared/SEED-MODELS.md, "Seed 002").
//!
//! Work in progress (issue 15): [`equations`] holds the CPU reference of the equilibrium; the
//! scene section, the registry line, the WGSL kernel and the output columns are still to come.

pub mod dual;
pub mod equations;
