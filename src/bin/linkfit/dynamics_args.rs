//! The inverse-dynamics options of `linkfit fit` (`--dynamics`, `--mass`, `--grf`,
//! `--grf-setup`, `--plate`, `--moments-in`), flattened into its arguments.

use linkfit::pipeline::{DynamicsRequest, MomentFrame, PlateAssignment};

/// The frame of the joint force and moment columns on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum MomentsIn {
    /// The proximal segment's anatomical frame.
    #[default]
    Proximal,
    /// The distal segment's anatomical frame.
    Distal,
    /// The joint coordinate system of the angle sequence.
    Jcs,
    /// The lab frame.
    Lab,
}

/// Inverse dynamics: joint forces, moments and powers from the fitted chain and the ground
/// reactions (the C3D's force platforms, or an OpenSim external-loads pair).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct DynamicsArgs {
    /// Compute joint forces, moments and powers (`OUT/dynamics.csv`); the model must declare
    /// its segments' inertial parameters.
    #[arg(long)]
    pub dynamics: bool,
    /// Body mass in kg (else the C3D's PROCESSING:Bodymass or SUBJECT:WEIGHT; never guessed).
    #[arg(long, value_name = "KG", requires = "dynamics")]
    pub mass: Option<f64>,
    /// Ground reactions from an OpenSim external-loads data file (.mot/.sto) instead of the
    /// C3D's force platforms; needs --grf-setup.
    #[arg(long, value_name = "FILE", requires_all = ["dynamics", "grf_setup"])]
    pub grf: Option<std::path::PathBuf>,
    /// The OpenSim ExternalLoads setup (.xml) of --grf: which columns go to which body.
    #[arg(long, value_name = "FILE", requires = "grf")]
    pub grf_setup: Option<std::path::PathBuf>,
    /// Put plate N's contacts on a foot: N=right, N=left, N=<segment>, or N=none to ignore the
    /// plate (repeatable). Plates not named are assigned to the foot over their centre of
    /// pressure.
    #[arg(long, value_name = "N=SIDE", value_parser = parse_plate, requires = "dynamics")]
    pub plate: Vec<PlateAssignment>,
    /// The frame of the joint force and moment columns of dynamics.csv.
    #[arg(long, value_enum, default_value = "proximal", requires = "dynamics")]
    pub moments_in: MomentsIn,
}

fn parse_plate(s: &str) -> Result<PlateAssignment, String> {
    let (n, to) = s
        .split_once('=')
        .ok_or_else(|| format!("{s:?}: expected N=SIDE, e.g. 1=right"))?;
    let plate: usize = n
        .trim()
        .parse()
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| format!("{s:?}: the plate number {n:?} is not a whole number from 1"))?;
    let to = to.trim();
    if to.is_empty() {
        return Err(format!(
            "{s:?}: say which foot (right, left, a segment) or none"
        ));
    }
    Ok(PlateAssignment {
        plate,
        to: to.to_string(),
    })
}

impl DynamicsArgs {
    /// The request's dynamics part, when `--dynamics` is given.
    pub fn request(&self) -> Option<DynamicsRequest> {
        self.dynamics.then(|| DynamicsRequest {
            mass_kg: self.mass,
            grf: self.grf.as_deref().map(|p| p.display().to_string()),
            grf_setup: self.grf_setup.as_deref().map(|p| p.display().to_string()),
            plates: self.plate.clone(),
            moments_in: match self.moments_in {
                MomentsIn::Proximal => MomentFrame::Proximal,
                MomentsIn::Distal => MomentFrame::Distal,
                MomentsIn::Jcs => MomentFrame::Jcs,
                MomentsIn::Lab => MomentFrame::Lab,
            },
        })
    }

    /// The input files these options name (so that `--out` never holds one).
    pub fn inputs(&self) -> Vec<std::path::PathBuf> {
        self.grf.iter().chain(&self.grf_setup).cloned().collect()
    }
}
