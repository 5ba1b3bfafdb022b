//! `poses.csv`, `angles.csv`, `joint_centres.trc` and `vmarkers.trc`.

use std::io::Write;
use std::path::Path;

use nalgebra::Vector3;

use linkfit_core::estimate::{EulerAngles, Fit, SegmentFrames, Sequence};
use linkfit_data::trial::{LengthUnit, Markers, MarkersError, Trial};
use linkfit_io::atomic::Staged;
use linkfit_io::number::{push_fixed, push_u64};
use linkfit_io::rows::write_rows;
use linkfit_io::trc::{self, Layout};
use linkfit_io::Error;

/// Decimals of positions in metres (micrometres).
const POS_DECIMALS: u32 = 6;
/// Decimals of posture-matrix entries.
const ROT_DECIMALS: u32 = 9;
/// Decimals of angles in degrees.
const DEG_DECIMALS: u32 = 6;
/// Decimals of times in seconds.
const TIME_DECIMALS: u32 = 6;

/// Appends the two columns every table of a fit begins with: `frame` (the file's frame number)
/// and `time_s` (from the trial's start).
pub(crate) fn push_frame_time(buf: &mut Vec<u8>, fit: &Fit, t: usize) {
    push_u64(buf, fit.first_frame as u64 + t as u64);
    buf.push(b',');
    push_fixed(buf, fit.time_s(t), TIME_DECIMALS);
}

/// Writes `poses.csv`: `frame,time_s`, then per segment `<seg>_ox,<seg>_oy,<seg>_oz` (link
/// origin, m, global) and `<seg>_r11 ... <seg>_r33` (the posture A, row-major). A segment
/// without a pose in a frame has empty fields there. `frame` is the file's frame number.
pub fn poses_csv(fit: &Fit, w: &mut impl Write) -> std::io::Result<()> {
    let links: Vec<(&str, &SegmentFrames)> = fit
        .segments
        .iter()
        .map(|s| (s.name.as_str(), &s.link))
        .collect();
    poses_csv_of(fit, &links, w)
}

/// [`poses_csv`] of the link poses `links` (segment name, poses), one per segment of `fit`
/// (whose frame numbers and times are used).
pub(crate) fn poses_csv_of(
    fit: &Fit,
    links: &[(&str, &SegmentFrames)],
    w: &mut impl Write,
) -> std::io::Result<()> {
    let mut head = String::from("frame,time_s");
    for (name, _) in links {
        for c in ["ox", "oy", "oz"] {
            head.push_str(&format!(",{name}_{c}"));
        }
        for i in 1..=3 {
            for j in 1..=3 {
                head.push_str(&format!(",{name}_r{i}{j}"));
            }
        }
    }
    head.push('\n');
    w.write_all(head.as_bytes())?;
    write_rows(w, fit.n_frames, |t, buf| {
        push_frame_time(buf, fit, t);
        for (_, link) in links {
            match link.pose(t) {
                Some(p) => {
                    for k in 0..3 {
                        buf.push(b',');
                        push_fixed(buf, p.origin[k], POS_DECIMALS);
                    }
                    for i in 0..3 {
                        for j in 0..3 {
                            buf.push(b',');
                            push_fixed(buf, p.rotation[(i, j)], ROT_DECIMALS);
                        }
                    }
                }
                None => buf.extend_from_slice(&[b','; 12]),
            }
        }
        buf.push(b'\n');
    })
}

/// Writes `angles.csv`: `frame,time_s`, then `<seg>_phi,<seg>_theta,<seg>_psi` for every
/// segment's link posture (global) and `<joint>_phi,_theta,_psi` for every joint's relative
/// posture `A_parent^T A_child`, x-y-z Euler angles in degrees. Missing postures leave empty
/// fields. These are angles of the tentative frames (Step 1), not anatomical angles.
pub fn angles_csv(fit: &Fit, w: &mut impl Write) -> std::io::Result<()> {
    let mut head = String::from("frame,time_s");
    for name in fit
        .segments
        .iter()
        .map(|s| &s.name)
        .chain(fit.joints.iter().map(|j| &j.name))
    {
        for a in ["phi", "theta", "psi"] {
            head.push_str(&format!(",{name}_{a}"));
        }
    }
    head.push('\n');
    w.write_all(head.as_bytes())?;
    let deg = 180.0 / std::f64::consts::PI;
    write_rows(w, fit.n_frames, |t, buf| {
        push_frame_time(buf, fit, t);
        let segs = fit
            .segments
            .iter()
            .map(|s| s.link.pose(t).map(|p| p.rotation));
        let joints = fit.joints.iter().map(|j| {
            match (
                fit.segments[j.parent].link.pose(t),
                fit.segments[j.child].link.pose(t),
            ) {
                (Some(u), Some(l)) => Some(u.rotation.tr_mul(&l.rotation)),
                _ => None,
            }
        });
        for a in segs.chain(joints) {
            match a {
                Some(a) => {
                    let e = EulerAngles::of(&a, Sequence::Xyz);
                    for v in [e.phi, e.theta, e.psi] {
                        buf.push(b',');
                        push_fixed(buf, v * deg, DEG_DECIMALS);
                    }
                }
                None => buf.extend_from_slice(b",,,"),
            }
        }
        buf.push(b'\n');
    })
}

/// The TRC layout of a fit's computed trajectories (`labels`), in millimetres.
fn layout<'a>(fit: &Fit, file_name: &'a str, labels: &'a [String]) -> Layout<'a> {
    Layout {
        file_name,
        rate_hz: fit.point_rate_hz,
        first_frame: fit.first_frame,
        units: LengthUnit::Mm,
        labels,
        n_frames: fit.n_frames,
    }
}

fn trial_of(
    fit: &Fit,
    labels: Vec<String>,
    samples: Vec<Option<Vector3<f64>>>,
) -> Result<Trial, MarkersError> {
    let markers = Markers::from_samples(labels, fit.n_frames, samples)?;
    let mut t = Trial::from_markers(markers, fit.point_rate_hz);
    t.first_frame = fit.first_frame;
    t.units = LengthUnit::Mm;
    t.source = format!("linkfit fit of {}", fit.source);
    Ok(t)
}

fn set(slot: &mut [f64; 3], p: Option<Vector3<f64>>) {
    *slot = p.map_or([f64::NAN; 3], |p| [p.x, p.y, p.z]);
}

/// The labels of `joint_centres.trc`: the joint names.
fn centre_labels(fit: &Fit) -> Vec<String> {
    fit.joints.iter().map(|j| j.name.clone()).collect()
}

/// The rows of `joint_centres.trc`.
fn centre_rows(fit: &Fit) -> impl Fn(usize, &mut [[f64; 3]]) + Sync + '_ {
    |t: usize, row: &mut [[f64; 3]]| {
        for (slot, j) in row.iter_mut().zip(&fit.joints) {
            set(slot, j.centres.get(t).copied().flatten());
        }
    }
}

/// The labels of `vmarkers.trc`: the markers'.
fn vmarker_labels(fit: &Fit) -> Vec<String> {
    fit.vmarkers.iter().map(|v| v.label.clone()).collect()
}

/// The rows of `vmarkers.trc`.
fn vmarker_rows(fit: &Fit) -> impl Fn(usize, &mut [[f64; 3]]) + Sync + '_ {
    |t: usize, row: &mut [[f64; 3]]| {
        for (slot, v) in row.iter_mut().zip(&fit.vmarkers) {
            set(slot, v.position(&fit.segments[v.segment].link, t));
        }
    }
}

/// Writes `path` (atomically) as the TRC file of the joint-centre trajectories: the trial of
/// [`joint_centre_trial`], computed frame by frame as it is written.
pub fn write_joint_centres_trc(path: &Path, fit: &Fit) -> Result<(), Error> {
    stage_joint_centres_trc(path, fit)?.commit()
}

/// [`write_joint_centres_trc`] up to the sync and rename (see [`Staged`]).
pub(crate) fn stage_joint_centres_trc(path: &Path, fit: &Fit) -> Result<Staged, Error> {
    let (labels, rows) = (centre_labels(fit), centre_rows(fit));
    let name = file_name(path);
    trc::stage_frames(path, &layout(fit, &name, &labels), rows)
}

/// Writes the TRC text of the joint-centre trajectories into `w` (`file_name` on its first
/// line), as [`write_joint_centres_trc`] writes it into its file.
pub fn joint_centres_trc(fit: &Fit, file_name: &str, w: &mut impl Write) -> std::io::Result<()> {
    let (labels, rows) = (centre_labels(fit), centre_rows(fit));
    trc::write_frames_into(w, &layout(fit, file_name, &labels), rows)
}

/// Writes `path` (atomically) as the TRC file of the v-marker trajectories: the trial of
/// [`vmarker_trial`], computed frame by frame as it is written.
pub fn write_vmarkers_trc(path: &Path, fit: &Fit) -> Result<(), Error> {
    stage_vmarkers_trc(path, fit)?.commit()
}

/// [`write_vmarkers_trc`] up to the sync and rename (see [`Staged`]).
pub(crate) fn stage_vmarkers_trc(path: &Path, fit: &Fit) -> Result<Staged, Error> {
    let (labels, rows) = (vmarker_labels(fit), vmarker_rows(fit));
    let name = file_name(path);
    trc::stage_frames(path, &layout(fit, &name, &labels), rows)
}

/// Writes the TRC text of the v-marker trajectories into `w` (`file_name` on its first line),
/// as [`write_vmarkers_trc`] writes it into its file.
pub fn vmarkers_trc(fit: &Fit, file_name: &str, w: &mut impl Write) -> std::io::Result<()> {
    let (labels, rows) = (vmarker_labels(fit), vmarker_rows(fit));
    trc::write_frames_into(w, &layout(fit, file_name, &labels), rows)
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The joint-centre trajectories as a trial (labels = joint names; positions m, global;
/// written in mm). [`MarkersError`] when `fit`'s joint trajectories do not all have
/// `fit.n_frames` samples.
pub fn joint_centre_trial(fit: &Fit) -> Result<Trial, MarkersError> {
    let labels = fit.joints.iter().map(|j| j.name.clone()).collect();
    let samples = (0..fit.n_frames)
        .flat_map(|t| {
            fit.joints
                .iter()
                .map(move |j| j.centres.get(t).copied().flatten())
        })
        .collect();
    trial_of(fit, labels, samples)
}

/// The v-marker trajectories as a trial (labels = marker labels; positions m, global;
/// written in mm). [`MarkersError`] when a v-marker's link does not have `fit.n_frames` poses.
pub fn vmarker_trial(fit: &Fit) -> Result<Trial, MarkersError> {
    let labels = fit.vmarkers.iter().map(|v| v.label.clone()).collect();
    let samples = (0..fit.n_frames)
        .flat_map(|t| {
            fit.vmarkers
                .iter()
                .map(move |v| v.position(&fit.segments[v.segment].link, t))
        })
        .collect();
    trial_of(fit, labels, samples)
}
