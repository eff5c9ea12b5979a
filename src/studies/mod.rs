//! Studies built on the engine and the models: [`refine`] (the optimum of a sweep of any model
//! by a multi-level grid), [`robust`] (a robot design under valve-coefficient errors),
//! [`bench`] (the robot's speed-accuracy trade, with peer baselines), [`rsm`] (response
//! surfaces, ANOVA and desirability optima of a design), [`sobol`] (Sobol indices of a
//! Saltelli design) and [`plan`] (a design over any factors, for runs made elsewhere).

pub mod bench;
pub mod plan;
pub mod refine;
pub mod robust;
pub mod rsm;
pub mod sobol;
