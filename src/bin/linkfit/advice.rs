//! Which command-line flag to use: the library says which option of a fit helps with an error
//! or a warning ([`linkfit::remedy`]); the command line spells it as its flag and adds it in
//! parentheses.

use linkfit::estimate::Warning;
use linkfit::pipeline::PipelineError;
use linkfit::remedy::{self, Remedy};

/// The flag of a remedy.
fn flag(r: Remedy) -> String {
    match r {
        Remedy::Map => "--map FILE".into(),
        Remedy::Static => "--static TRIAL".into(),
        Remedy::FramesCluster => "--frames cluster".into(),
        Remedy::ClusterTolerance => "--cluster-tolerance-mm MM".into(),
        Remedy::Lowpass => "--lowpass HZ".into(),
        Remedy::Mass => "--mass KG".into(),
        Remedy::Plate => "--plate N=SIDE".into(),
        Remedy::PlateNone(p) => format!("--plate {p}=none"),
        Remedy::Out => "--out".into(),
        Remedy::ForceOrOut => "--force, or another --out".into(),
    }
}

/// The flag that helps with `e` (any error in its chain), if one does.
pub fn for_error(e: &anyhow::Error) -> Option<String> {
    e.chain().find_map(remedy::for_error).map(flag)
}

/// The flag that helps with a warning, if one does.
pub fn for_warning(w: &Warning) -> Option<String> {
    remedy::for_warning(w).map(flag)
}

/// The flag that helps with a note of a fit, if one does.
pub fn for_note(note: &str) -> Option<String> {
    remedy::for_note(note).map(flag)
}

/// The flag for a failed trial of a batch.
pub fn for_pipeline(e: &PipelineError) -> Option<String> {
    remedy::for_pipeline(e).map(flag)
}

/// `message`, with the flag that helps in parentheses.
pub fn with_flag(message: impl std::fmt::Display, flag: Option<&str>) -> String {
    remedy::with_remedy(message, flag)
}
