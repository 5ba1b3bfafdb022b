//! C3D trials rewritten for a test: any edit of the trial and its parameters ([`rewrite`]),
//! every marker moved ([`map_markers`]), and the lab turned to another vertical ([`TURNS`],
//! [`turned_copy`], [`says_vertical`]).

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

/// `src` rewritten to `dst` after `edit` changed its trial and parameters.
pub fn rewrite(
    src: &Path,
    dst: &Path,
    edit: impl FnOnce(&mut linkfit::trial::Trial, &mut linkfit::io::c3d::Parameters),
) {
    let mut rec = linkfit::io::read(src).unwrap();
    let mut params = rec.c3d.take().unwrap();
    edit(&mut rec.trial, &mut params);
    linkfit::io::c3d::write_with_parameters(dst, &rec.trial, Some(&params)).unwrap();
}

/// Every marker sample of `t` replaced by `f` of it.
pub fn map_markers(t: &mut linkfit::trial::Trial, f: impl Fn(Vector3<f64>) -> Vector3<f64>) {
    for fr in 0..t.n_frames() {
        for i in 0..t.markers.labels().len() {
            let p = t.markers.get(fr, i).map(&f);
            t.markers.set(fr, i, p);
        }
    }
}

/// A turn of a Z-up lab's coordinates.
pub type Turn = fn(Vector3<f64>) -> Vector3<f64>;

/// The quarter and half turns that put a Z-up lab's vertical on the named axis.
pub const TURNS: [(&str, Turn); 5] = [
    ("+Y", |p| Vector3::new(p.x, p.z, -p.y)),
    ("-Y", |p| Vector3::new(p.x, -p.z, p.y)),
    ("+X", |p| Vector3::new(p.z, p.y, -p.x)),
    ("-X", |p| Vector3::new(-p.z, p.y, p.x)),
    ("-Z", |p| Vector3::new(p.x, -p.y, -p.z)),
];

/// `src` with every marker turned by `turn` (the lab whose vertical is `up`), written as
/// `dir/UP-NAME`; its path.
pub fn turned_copy(src: &Path, dir: &Path, up: &str, name: &str, turn: Turn) -> PathBuf {
    let dst = dir.join(format!("{up}-{name}"));
    rewrite(src, &dst, |t, _| map_markers(t, turn));
    dst
}

/// Whether a fit's `notes` name the lab's vertical as `up`.
pub fn says_vertical(notes: &[String], up: &str) -> bool {
    notes
        .iter()
        .any(|n| n.contains("the lab's vertical in") && n.contains(&format!("is {up}")))
}
