//! The steps called one by one, as plain functions of plain data: Step 1 of one segment over a
//! whole trial (`estimate::segment_frames`), and Step 3 from link poses and joint vectors
//! without a `Fit` (`estimate::anatomy::kinematics_from_links`). Checked against a triad frame
//! worked here from the raw markers by the paper's definition, against the connected chain built
//! here by Eq. 5, and against the whole fit.

use linkfit::estimate::anatomy::kinematics_from_links;
use linkfit::estimate::chain::ChainJoint;
use linkfit::estimate::{
    anatomical_kinematics, fit, joint_geometry, segment_frames, tentative_frames, AnatomyError,
    AnatomyOptions, FitError, FitOptions, FrameChoice, Pose, SegmentFrames,
};
use linkfit::model::builtin;
use linkfit::simulate::{simulate, SimOptions};
use nalgebra::{Matrix3, Vector3};

fn walk() -> linkfit::simulate::Simulation {
    simulate(&SimOptions {
        frames: 400,
        ..Default::default()
    })
    .unwrap()
}

/// The paper's triad frame of three points, from its definition: origin the centroid, x'
/// towards the incenter, z' the unit normal (p2 - p1) x (p3 - p1), y' = z' x x'.
fn paper_triad(
    p1: Vector3<f64>,
    p2: Vector3<f64>,
    p3: Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>) {
    let (a, b, c) = ((p2 - p3).norm(), (p1 - p3).norm(), (p1 - p2).norm());
    let centroid = (p1 + p2 + p3) / 3.0;
    let incenter = (p1 * a + p2 * b + p3 * c) / (a + b + c);
    let z = (p2 - p1).cross(&(p3 - p1)).normalize();
    let x = (incenter - centroid).normalize();
    (centroid, Matrix3::from_columns(&[x, z.cross(&x), z]))
}

#[test]
fn step_1_of_one_segment_is_the_fit_s_and_the_paper_s() {
    let sim = walk();
    let model = builtin::paper_right_leg();
    let opts = FitOptions::default();
    let all = tentative_frames(&sim.trial, &model, &opts).unwrap();
    for s in 0..model.segments.len() {
        let one = segment_frames(&sim.trial, &model, s, &opts).unwrap();
        assert_eq!(one, all.segments[s], "{}", model.segments[s].name);
        assert_eq!(one.len(), sim.trial.n_frames());
    }
    // The thigh's triad (GT, LE, ME) by the paper's definition, in every frame with its markers.
    let thigh = segment_frames(&sim.trial, &model, 1, &opts).unwrap();
    let m = |name: &str, t: usize| {
        sim.trial
            .markers
            .get(t, sim.trial.markers.index_of(name).unwrap())
    };
    let mut checked = 0;
    for t in 0..sim.trial.n_frames() {
        match (m("GT", t), m("LE", t), m("ME", t)) {
            (Some(a), Some(b), Some(c)) => {
                let (o, r) = paper_triad(a, b, c);
                let got = thigh.pose(t).unwrap();
                assert!((got.origin - o).norm() < 1e-12, "frame {t}");
                assert!((got.rotation - r).norm() < 1e-9, "frame {t}");
                checked += 1;
            }
            _ => assert!(
                thigh.pose(t).is_none(),
                "frame {t} has a pose without its markers"
            ),
        }
    }
    assert!(checked > 300, "{checked}");
    // The cluster method for one segment, and errors that name the segment.
    let cluster = FitOptions {
        frames: Some(FrameChoice::Cluster),
        ..FitOptions::default()
    };
    let shank = segment_frames(&sim.trial, &model, 2, &cluster).unwrap();
    assert!(shank.present() > 300);
    let e = segment_frames(&sim.trial, &model, 9, &opts).unwrap_err();
    assert!(matches!(e, FitError::InvalidModel { .. }), "{e}");
    let mut no_le = sim.trial.clone();
    let le = no_le.markers.index_of("LE").unwrap();
    no_le.markers.rename(le, "LE?".into());
    let e = segment_frames(&no_le, &model, 1, &opts).unwrap_err();
    assert!(
        matches!(&e, FitError::MarkersAbsent { markers, .. } if markers == &["LE".to_string()]),
        "{e}"
    );
    // Another segment does not need LE.
    assert!(segment_frames(&no_le, &model, 0, &opts).is_ok());
}

#[test]
fn step_3_from_link_poses_and_joint_vectors_is_the_fit_s() {
    let sim = walk();
    let model = builtin::paper_right_leg();
    let opts = FitOptions::default();
    let tentative = tentative_frames(&sim.trial, &model, &opts).unwrap();
    let (solutions, _) = joint_geometry(&sim.trial, &model, &tentative, &opts).unwrap();
    let joints = ChainJoint::of_model(&model, &solutions);
    // The connected chain by Eq. 5, written here: O_l = O_u + A_u r_un - A_l r_ln, the child
    // missing where its parent is.
    let mut links: Vec<SegmentFrames> = tentative.segments.clone();
    for j in &joints {
        let parent = links[j.parent].clone();
        for (t, l) in links[j.child].poses.iter_mut().enumerate() {
            *l = match (parent.pose(t), l.as_ref()) {
                (Some(u), Ok(c)) => Ok(Pose {
                    origin: u.origin + u.rotation * j.r_parent - c.rotation * j.r_child,
                    rotation: c.rotation,
                }),
                (None, Ok(_)) => Err(linkfit::estimate::MissingReason::ParentLinkMissing),
                (_, Err(r)) => Err(*r),
            };
        }
    }
    let anat = AnatomyOptions::default();
    let from_links = kinematics_from_links(&sim.trial, &model, &links, &joints, &anat).unwrap();
    let f = fit(&sim.trial, &model, &opts).unwrap();
    let from_fit = anatomical_kinematics(&sim.trial, &model, &f, &anat).unwrap();
    for (a, b) in from_links.segments.iter().zip(&from_fit.segments) {
        assert_eq!(a.transform, b.transform, "{}", a.name);
        for t in 0..sim.trial.n_frames() {
            match (a.poses.pose(t), b.poses.pose(t)) {
                (Some(p), Some(q)) => {
                    assert!((p.origin - q.origin).norm() < 1e-12, "{} {t}", a.name);
                    assert!((p.rotation - q.rotation).norm() < 1e-12, "{} {t}", a.name);
                }
                (p, q) => assert_eq!(p.is_none(), q.is_none(), "{} {t}", a.name),
            }
        }
    }
    assert_eq!(from_links.joints.len(), from_fit.joints.len());
    assert_eq!(from_links.regressions, from_fit.regressions);
    // Inputs that do not fit the model or the trial are named.
    let e = kinematics_from_links(&sim.trial, &model, &links[..3], &joints, &anat).unwrap_err();
    assert!(matches!(e, AnatomyError::LinksMismatch { .. }), "{e}");
    let mut short = links.clone();
    short[2].poses.pop();
    let e = kinematics_from_links(&sim.trial, &model, &short, &joints, &anat).unwrap_err();
    assert!(e.to_string().contains("segment shank"), "{e}");
    let mut swapped = joints.clone();
    swapped.swap(0, 1);
    let e = kinematics_from_links(&sim.trial, &model, &links, &swapped, &anat).unwrap_err();
    assert!(e.to_string().contains("joint hip"), "{e}");
}
