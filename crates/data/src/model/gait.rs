//! The heel and toe markers a foot segment declares for gait cycles (`heel = "CT"`,
//! `toe = "MTP2"`): checked to be points over the segment's own markers or landmarks.

use toml::Spanned;

use super::file::{parse_point, SegmentFile};
use super::{Point, Segment};

/// A message and the span of the file it is about.
type SpannedError = (std::ops::Range<usize>, String);

/// The segment's `heel` and `toe`, parsed and checked against its markers and landmarks.
pub(crate) fn heel_and_toe(
    file: &SegmentFile,
    seg: &Segment,
) -> Result<(Option<Point>, Option<Point>), SpannedError> {
    let one = |what: &str, v: &Option<Spanned<String>>| -> Result<Option<Point>, _> {
        let Some(v) = v else { return Ok(None) };
        let p = parse_point(v.get_ref()).map_err(|m| (v.span(), format!("{what}: {m}")))?;
        for m in p.markers() {
            if !seg.markers.iter().chain(&seg.landmarks).any(|x| x == m) {
                return Err((
                    v.span(),
                    format!(
                        "{what} {p}: {m:?} is not a marker or landmark of {} (markers: {})",
                        seg.name,
                        seg.markers
                            .iter()
                            .chain(&seg.landmarks)
                            .cloned()
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
        Ok(Some(p))
    };
    Ok((one("heel", &file.heel)?, one("toe", &file.toe)?))
}
