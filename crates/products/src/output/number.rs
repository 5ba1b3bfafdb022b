//! Fast fixed-point formatting of numbers for the CSV tables (a fit can have millions of
//! frames; `format!("{}")` of every number would dominate the run time).

/// Appends `x` with `decimals` digits after the point (at most 9), rounded half away from
/// zero; non-finite values and magnitudes beyond 1e9 fall back to Rust's own formatting.
pub(crate) fn push_fixed(buf: &mut Vec<u8>, x: f64, decimals: u32) {
    let decimals = decimals.min(9);
    let scale = 10u64.pow(decimals) as f64;
    if !x.is_finite() || x.abs() >= 1e9 {
        buf.extend_from_slice(format!("{x:.*}", decimals as usize).as_bytes());
        return;
    }
    let scaled = (x.abs() * scale).round() as u64;
    if x < 0.0 && scaled != 0 {
        buf.push(b'-');
    }
    let unit = 10u64.pow(decimals);
    push_u64(buf, scaled / unit);
    if decimals > 0 {
        buf.push(b'.');
        let mut frac = scaled % unit;
        let mut digits = [b'0'; 9];
        for d in (0..decimals as usize).rev() {
            digits[d] = b'0' + (frac % 10) as u8;
            frac /= 10;
        }
        buf.extend_from_slice(&digits[..decimals as usize]);
    }
}

/// Appends an unsigned integer in decimal.
pub(crate) fn push_u64(buf: &mut Vec<u8>, mut v: u64) {
    let mut tmp = [0u8; 20];
    let mut i = tmp.len();
    loop {
        i -= 1;
        tmp[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    buf.extend_from_slice(&tmp[i..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(x: f64, d: u32) -> String {
        let mut b = Vec::new();
        push_fixed(&mut b, x, d);
        String::from_utf8(b).unwrap()
    }

    #[test]
    fn fixed_point_matches_std_formatting() {
        for &x in &[
            0.0,
            1.5,
            -1.5,
            0.000_000_4,
            -0.000_000_4,
            123.456_789_1,
            -0.5,
            1e8 + 0.25,
        ] {
            for d in [0, 3, 6, 9] {
                let ours = f(x, d);
                let std = format!("{x:.*}", d as usize);
                // Rust rounds half to even on exact ties; compare values, not strings, there.
                let a: f64 = ours.parse().unwrap();
                let b: f64 = std.parse().unwrap();
                assert!(
                    (a - b).abs() <= 10f64.powi(-(d as i32)) + 1e-12,
                    "{x} {d}: {ours} vs {std}"
                );
            }
        }
        assert_eq!(f(-0.000_000_4, 6), "0.000000");
        assert_eq!(f(2.5, 2), "2.50");
        assert_eq!(f(-12.345_678, 3), "-12.346");
        assert_eq!(f(f64::NAN, 3), "NaN");
    }
}
