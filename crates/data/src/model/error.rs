//! Errors of model and label-map loading and checking.

use std::path::PathBuf;

/// What is wrong with a model, a label map, or a trial's fit to a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A model or map file could not be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A model or map file is not valid TOML or not of the expected shape.
    #[error("{}: {msg}", path.display())]
    Parse {
        /// The file (or `<built-in NAME>`).
        path: PathBuf,
        /// What is wrong, with line and column where known.
        msg: String,
    },
    /// The model's content is inconsistent (unknown parent, cycle, marker on two segments...).
    #[error("model {model}: {msg}")]
    Invalid {
        /// The model's name.
        model: String,
        /// What is wrong and where (segment, joint, marker).
        msg: String,
    },
    /// A model file's content is inconsistent: names the file, the line where known, and the
    /// segment, joint or marker concerned.
    #[error("{}{}: model {model}: {msg}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    InvalidFile {
        /// The file (or `<built-in NAME>`).
        path: PathBuf,
        /// The model's name as the file gives it.
        model: String,
        /// 1-based line of the offending entry, when known.
        line: Option<usize>,
        /// What is wrong and where (segment, joint, marker).
        msg: String,
    },
    /// A name is neither a built-in model nor a readable model file.
    #[error("no built-in model named {0:?} and no such file (built-ins: {1})")]
    UnknownModel(String, String),
    /// Two labels of a trial would get the same model name.
    #[error("{source_name}: labels {a:?} and {b:?} both map to model marker {target:?} (keep only one of them in the label map, or rename the other in the file)")]
    LabelClash {
        /// The trial's source.
        source_name: String,
        /// First label.
        a: String,
        /// Second label.
        b: String,
        /// The model marker both map to.
        target: String,
    },
}
