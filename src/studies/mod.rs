//! Studies built on the engine and the models: [`refine`] (the optimum of a sweep of any model
//! by a multi-level grid), [`robust`] (a robot design under valve-coefficient errors) and
//! [`bench`] (the robot's speed-accuracy trade, with peer baselines).

pub mod bench;
pub mod refine;
pub mod robust;
