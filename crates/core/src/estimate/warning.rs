//! What a fit says without stopping: fragile triads, undetermined or weakly determined joint
//! centres, far centres, unused cluster markers, missing frames.

/// Something the user should know about a fit that did not stop it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Warning {
    /// A triad's mean triangle is close to equilateral or to a line.
    FragileTriad {
        /// The segment.
        segment: String,
        /// Incenter–centroid distance of the mean triangle (m).
        incenter_centroid_m: f64,
        /// Smallest altitude of the mean triangle (m).
        min_altitude_m: f64,
    },
    /// A joint centre was undetermined along some direction(s), fixed from a prior or the
    /// midpoint of the frames' origins.
    Undetermined {
        /// The joint.
        joint: String,
        /// Free directions in the parent's tentative frame (unit vectors).
        axes_parent: Vec<[f64; 3]>,
        /// Worst-case shift (m) along each from a perturbation as large as the residual
        /// (`null` in JSON when numerically free).
        shift_bound_m: Vec<f64>,
        /// `prior mid(LE, ME)` or `midpoint of the frames' origins`.
        fixed_by: String,
        /// The model named a prior, but its markers were never present with both frames.
        prior_unavailable: bool,
    },
    /// A joint centre is weakly determined along some direction(s) and the model names no
    /// prior to fix them: the data's solution is kept.
    WeaklyDetermined {
        /// The joint.
        joint: String,
        /// The directions in the parent's tentative frame (unit vectors).
        axes_parent: Vec<[f64; 3]>,
        /// Worst-case shift (m) along each from a perturbation as large as the residual.
        shift_bound_m: Vec<f64>,
    },
    /// A joint vector is implausibly long.
    FarCentre {
        /// The joint.
        joint: String,
        /// The segment whose frame the vector is in.
        segment: String,
        /// Its length (m).
        distance_m: f64,
    },
    /// Some of a cluster segment's markers are never present together with the others and were
    /// left out of its reference shape.
    ClusterMarkersUnused {
        /// The segment.
        segment: String,
        /// The markers left out.
        markers: Vec<String>,
    },
    /// A segment's frame is missing in some frames.
    FramesMissing {
        /// The segment.
        segment: String,
        /// Frames without a link pose.
        frames: usize,
        /// Frames in the trial.
        of: usize,
    },
}

impl Warning {
    /// The joint the warning is about, if any.
    pub fn joint(&self) -> Option<&str> {
        match self {
            Warning::Undetermined { joint, .. }
            | Warning::WeaklyDetermined { joint, .. }
            | Warning::FarCentre { joint, .. } => Some(joint),
            _ => None,
        }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::FragileTriad {
                segment,
                incenter_centroid_m,
                min_altitude_m,
            } => write!(
                f,
                "segment {segment}: fragile triad (incenter {:.1} mm from the centroid, smallest altitude {:.1} mm): marker noise swings its x' axis; the cluster method (a least-squares fit of all the segment's markers) is more robust",
                incenter_centroid_m * 1e3,
                min_altitude_m * 1e3
            ),
            Warning::Undetermined {
                joint,
                axes_parent,
                shift_bound_m,
                fixed_by,
                prior_unavailable,
            } => {
                write!(f, "joint {joint}: centre undetermined along")?;
                for (a, b) in axes_parent.iter().zip(shift_bound_m) {
                    write!(f, " ({:.2}, {:.2}, {:.2})", a[0], a[1], a[2])?;
                    if b.is_finite() {
                        write!(f, " [could shift {:.1} cm]", b * 100.0)?;
                    } else {
                        write!(f, " [no information]")?;
                    }
                }
                write!(f, " (parent's tentative frame); fixed by the {fixed_by}")?;
                if *prior_unavailable {
                    write!(f, " (the model's prior was unavailable)")?;
                }
                Ok(())
            }
            Warning::WeaklyDetermined {
                joint,
                axes_parent,
                shift_bound_m,
            } => {
                write!(f, "joint {joint}: centre weakly determined along")?;
                for (a, b) in axes_parent.iter().zip(shift_bound_m) {
                    write!(
                        f,
                        " ({:.2}, {:.2}, {:.2}) [could shift {:.1} cm]",
                        a[0],
                        a[1],
                        a[2],
                        b * 100.0
                    )?;
                }
                write!(f, " (parent's tentative frame); no prior in the model to fix it")
            }
            Warning::FarCentre {
                joint,
                segment,
                distance_m,
            } => write!(
                f,
                "joint {joint}: centre {:.2} m from the origin of {segment}'s tentative frame",
                distance_m
            ),
            Warning::ClusterMarkersUnused { segment, markers } => write!(
                f,
                "segment {segment}: markers {} never present with the others, not used",
                markers.join(", ")
            ),
            Warning::FramesMissing {
                segment,
                frames,
                of,
            } => write!(f, "segment {segment}: no pose in {frames} of {of} frames"),
        }
    }
}
