//! External loads measured outside the C3D: the ground reactions of an OpenSim external-loads
//! pair (a `.mot`/`.sto` data file and the `ExternalLoads` `.xml` that says which columns are
//! which force, and the body each is applied to). The reader is in `linkfit_io::grf`; inverse
//! dynamics (`linkfit_core::dynamics`) takes this type.

/// One external force, sampled at its own times (lab/ground frame; N, m, N·m).
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalForce {
    /// The force's name in the setup (`right`, `left`…).
    pub name: String,
    /// The body it is applied to (`calcn_r`…), as the setup names it.
    pub body: String,
    /// Sample times (s), increasing.
    pub time_s: Vec<f64>,
    /// Force (N) per sample.
    pub force: Vec<[f64; 3]>,
    /// Point of application (m) per sample.
    pub point: Vec<[f64; 3]>,
    /// Torque (N·m) per sample, applied besides the force (zero when the setup names none).
    pub torque: Vec<[f64; 3]>,
}

/// The external forces of one trial, and where they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalLoads {
    /// The data file, for messages.
    pub source: String,
    /// The forces.
    pub forces: Vec<ExternalForce>,
}
