//! Numbers as text, for every table linkfit writes (TRC, CSV, the output folder's tables, the
//! OpenSim and BVH exports): one formatter, so that every file says the same number the same way.
//!
//! A fit of a million frames writes over a hundred million numbers, so formatting is the
//! bulk of writing an output folder, and `format!("{x:.6}")` of each would dominate a run.
//! Each function appends ASCII to a `Vec<u8>` without allocating (the buffer grows only when
//! full): digits are made in a fixed-size array on the stack and copied in one fixed-length
//! move, then the vector is cut to the number's length.
//!
//! - [`push_fixed`]: a fixed number of decimals (`12.345679`), as the CSV tables and exports
//!   write positions, postures and angles;
//! - [`push_significant`]: 12 significant digits, trailing zeros dropped (`246.329`,
//!   `-0.0517`, `1e-4`), as the TRC and CSV trial writers write coordinates;
//! - [`push_u64`]: an unsigned integer (frame numbers), by the `itoa` crate.
//!
//! **Rounding.** Decimals are those of the exact binary value, rounded to nearest, ties (a
//! value exactly half-way, such as 0.0078125 to six decimals) away from zero. Exact ties are
//! common in files from float-stored C3Ds (−388.4306640625 mm has 13 significant digits, the
//! 13th a 5), and linkfit's TRC, CSV and tables always rounded them away from zero; Rust's
//! `{:.8}`, which the BVH and OpenSim exports used before, rounds them to even, so an exact tie
//! there now ends the other way (one number of the BVH of `Qualisys.c3d`). The fast path scales by a power of ten in floating
//! point and rounds the product; a product within its own rounding error of a half-way point
//! is settled exactly (the product's error, recovered by a fused multiply-add, is exact), so
//! every digit written is the correctly rounded one. (Rounding the scaled product alone, as
//! linkfit did before, wrote the last digit wrong in about one number in 150 of the CSV of a
//! float-stored C3D, whose millimetres divided by 1000 land next to half-way points, and in
//! about one in 35,000 of a fit's TRC files.)
//! Values too large for the fast path (more than 15 digits before the rounding position) and
//! non-finite values go through Rust's own formatting, which is exact too. A value that rounds
//! to zero is written without a sign (`0.000000`, where Rust writes `-0.000000` for a tiny
//! negative number).
//!
//! **Why not a crate for the decimals.** `ryu` and `zmij` write the *shortest* digits that
//! read back to the same double (up to 17), not a fixed number of decimals or significant
//! digits, so they cannot write these files' digits. Measured (`cargo bench --bench number`,
//! instructions a number counted by callgrind, numbers like a fit's: positions in metres,
//! postures, angles, millimetres): [`push_fixed`] with 6 decimals 135, with 9 decimals 151,
//! [`push_significant`] 245; `write!` with `{:.6}` 929; `ryu`'s shortest form 363. Integers:
//! `itoa` 95 and a digit-pair loop of our own 86, within a few percent in time, so the
//! well-kept crate is used.

use std::io::Write as _;

/// Exact powers of ten representable in f64 (10^0 ..= 10^22).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Powers of ten as integers (10^0 ..= 10^19).
const POW10_U64: [u64; 20] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
    10_000_000_000,
    100_000_000_000,
    1_000_000_000_000,
    10_000_000_000_000,
    100_000_000_000_000,
    1_000_000_000_000_000,
    10_000_000_000_000_000,
    100_000_000_000_000_000,
    1_000_000_000_000_000_000,
    10_000_000_000_000_000_000,
];

/// 2^53: below it every integer is a double, and the fast path's product keeps its units.
const TWO_POW_53: f64 = 9_007_199_254_740_992.0;

/// Most decimals [`push_fixed`] writes.
pub const MAX_DECIMALS: u32 = 15;

/// Significant digits written by [`push_significant`].
pub const SIGNIFICANT_DIGITS: i32 = 12;

/// Two-digit decimal strings "00" to "99".
const DIGIT_PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
    2021222324252627282930313233343536373839404142434445464748495051525354555657585960616263646566676869\
    707172737475767778798081828384858687888990919293949596979899";

/// Bytes of the stack buffer a number is made in: a sign, up to 16 integer digits, the point
/// and up to 15 decimals fit, with room to spare for the fixed-length copy.
const BUF_LEN: usize = 48;

/// `a · 10^d` (`a ≥ 0`, finite) rounded to the nearest integer, ties up, exactly; `None`
/// when the product reaches 2^53 (the caller then formats otherwise).
#[inline(always)]
fn round_scaled(a: f64, d: usize) -> Option<u64> {
    let p = POW10[d];
    let s = a * p;
    if s >= TWO_POW_53 {
        return None;
    }
    // The integer part by truncation (0 ≤ s < 2^53: the signed conversions are single
    // instructions, where `floor` may be a libm call and the unsigned ones need fix-ups).
    let n = s as i64;
    // Exact: s < 2^53, so its integer part and fraction are doubles.
    let r = s - n as f64;
    let n = n as u64;
    // |a·p − s| ≤ s · 2^-53: decide directly unless r is that close to one half.
    let tol = s * (2.0 / TWO_POW_53);
    let up = if (r - 0.5).abs() > tol {
        r > 0.5
    } else {
        // The product's rounding error, exactly (fused multiply-add): a·p = s + e. The sign
        // of (r − 0.5) + e is that of c + e with c = r − 0.5 exact (Sterbenz), so compare.
        let e = a.mul_add(p, -s);
        let c = r - 0.5;
        c >= -e
    };
    Some(n + u64::from(up))
}

/// `(n / 10^k, n % 10^k)` for `k` ≤ 15, each a division by a constant (a multiplication),
/// where dividing by a power looked up at run time would be a slow hardware division.
#[inline(always)]
fn split_pow10(n: u64, k: usize) -> (u64, u64) {
    macro_rules! by {
        ($p:expr) => {
            (n / $p, n % $p)
        };
    }
    match k {
        0 => (n, 0),
        1 => by!(10),
        2 => by!(100),
        3 => by!(1_000),
        4 => by!(10_000),
        5 => by!(100_000),
        6 => by!(1_000_000),
        7 => by!(10_000_000),
        8 => by!(100_000_000),
        9 => by!(1_000_000_000),
        10 => by!(10_000_000_000),
        11 => by!(100_000_000_000),
        12 => by!(1_000_000_000_000),
        13 => by!(10_000_000_000_000),
        14 => by!(100_000_000_000_000),
        _ => by!(1_000_000_000_000_000),
    }
}

/// Number of decimal digits of `n` (1 for 0).
#[inline(always)]
fn digit_count(n: u64) -> usize {
    let mut k = 1;
    while k < 20 && n >= POW10_U64[k] {
        k += 1;
    }
    k
}

/// Writes exactly `width` decimal digits of `n` (zero-padded on the left; `n < 10^width`)
/// ending at `end` in `buf`, two at a time (32-bit arithmetic below 2^32).
#[inline(always)]
fn write_digits(buf: &mut [u8; BUF_LEN], end: usize, n: u64, width: usize) {
    let start = end - width;
    let mut i = end;
    let mut n = n;
    // Above 2^32 (at most 16 digits here), peel 8 digits at a time in 64 bits.
    while n > u64::from(u32::MAX) && i >= start + 8 {
        let mut low = (n % 100_000_000) as u32;
        n /= 100_000_000;
        for _ in 0..4 {
            let r = (low % 100) as usize * 2;
            low /= 100;
            i -= 2;
            buf[i..i + 2].copy_from_slice(&DIGIT_PAIRS[r..r + 2]);
        }
    }
    let mut m = n as u32;
    while i >= start + 2 {
        let r = (m % 100) as usize * 2;
        m /= 100;
        i -= 2;
        buf[i..i + 2].copy_from_slice(&DIGIT_PAIRS[r..r + 2]);
    }
    if i > start {
        buf[start] = b'0' + (m % 10) as u8;
    }
}

/// Appends the first `len` bytes of a stack buffer to `out`: one copy of constant length
/// (inlined, no call into `memcpy` for a handful of bytes), then the vector is cut to `len`.
#[inline(always)]
fn append(out: &mut Vec<u8>, digits: &[u8; BUF_LEN], len: usize) {
    let at = out.len();
    out.extend_from_slice(digits);
    out.truncate(at + len);
}

/// Lays out `[-]int[.frac]` at the start of `buf` (`frac` with exactly `width` digits, none
/// when `width` is 0) and returns its length.
#[inline(always)]
fn layout(buf: &mut [u8; BUF_LEN], negative: bool, int: u64, frac: u64, width: usize) -> usize {
    let mut at = 0;
    if negative {
        buf[0] = b'-';
        at = 1;
    }
    let nd = digit_count(int);
    write_digits(buf, at + nd, int, nd);
    at += nd;
    if width > 0 {
        buf[at] = b'.';
        at += 1 + width;
        write_digits(buf, at, frac, width);
    }
    at
}

/// Appends what Rust's formatting writes for `args`, for the rare values the fast paths do
/// not take (writing into a `Vec` cannot fail).
fn push_fmt(out: &mut Vec<u8>, args: std::fmt::Arguments<'_>) {
    let _ = out.write_fmt(args);
}

/// Appends `x` with `decimals` digits after the point (at most [`MAX_DECIMALS`]), correctly
/// rounded (see the module documentation). Non-finite values are written as Rust writes them
/// (`NaN`, `inf`, `-inf`); magnitudes of 10^9 and above, and those whose digits do not fit the
/// fast path, through Rust's own exact formatting.
#[inline(always)]
pub fn push_fixed(out: &mut Vec<u8>, x: f64, decimals: u32) {
    let d = decimals.min(MAX_DECIMALS) as usize;
    let a = x.abs();
    let n = if a < 1e9 { round_scaled(a, d) } else { None };
    let Some(n) = n else {
        push_fmt(out, format_args!("{x:.d$}"));
        return;
    };
    let (int, frac) = split_pow10(n, d);
    let mut buf = [0u8; BUF_LEN];
    let len = layout(&mut buf, x < 0.0 && n != 0, int, frac, d);
    append(out, &buf, len);
}

/// Appends a number with [`SIGNIFICANT_DIGITS`] significant digits (every integer digit from
/// 10^12 to 10^15) in plain decimal notation, trailing zeros dropped (`246.329`, `-0.0517`, `0`), or in exponent notation with the same
/// digits (`-1e-4`, `2.5e15`) below 10^-3 or from 10^15 in magnitude. Non-finite values are
/// written `NaN`.
#[inline(always)]
pub fn push_significant(out: &mut Vec<u8>, v: f64) {
    if v == 0.0 {
        out.push(b'0');
        return;
    }
    if !v.is_finite() {
        out.extend_from_slice(b"NaN");
        return;
    }
    let a = v.abs();
    if !(1e-3..1e15).contains(&a) {
        push_exponent(out, v);
        return;
    }
    // e: digits before the decimal point, 10^(e-1) <= a < 10^e (e <= 0 below 1).
    let e: i32 = if a >= 1.0 {
        let mut e = 1;
        while e < 16 && a >= POW10[e as usize] {
            e += 1;
        }
        e
    } else if a >= 0.1 {
        0
    } else if a >= 0.01 {
        -1
    } else {
        -2
    };
    let decimals = (SIGNIFICANT_DIGITS - e).max(0) as usize;
    // a · 10^decimals < 10^13 here, far below 2^53.
    let Some(n) = round_scaled(a, decimals) else {
        push_exponent(out, v);
        return;
    };
    let (int, mut frac) = split_pow10(n, decimals);
    // Trailing zeros of the fraction are dropped.
    let mut width = decimals;
    while width > 0 && frac % 10 == 0 {
        frac /= 10;
        width -= 1;
    }
    let mut buf = [0u8; BUF_LEN];
    let len = layout(&mut buf, v < 0.0 && n != 0, int, frac, width);
    append(out, &buf, len);
}

/// [`push_significant`]'s exponent form: Rust's `{:.11e}` with the mantissa's trailing zeros
/// dropped (`1.5e-4`, `-2e15`).
fn push_exponent(out: &mut Vec<u8>, v: f64) {
    let mut buf = [0u8; BUF_LEN];
    let mut cursor = std::io::Cursor::new(&mut buf[..]);
    let prec = (SIGNIFICANT_DIGITS - 1) as usize;
    if write!(cursor, "{v:.prec$e}").is_err() {
        push_fmt(out, format_args!("{v:.prec$e}"));
        return;
    }
    let len = cursor.position() as usize;
    let text = &buf[..len];
    let e_at = text.iter().position(|&c| c == b'e').unwrap_or(len);
    let (mant, exp) = text.split_at(e_at);
    let mut m = mant.len();
    if mant.contains(&b'.') {
        while m > 0 && mant[m - 1] == b'0' {
            m -= 1;
        }
        if m > 0 && mant[m - 1] == b'.' {
            m -= 1;
        }
    }
    out.extend_from_slice(&mant[..m]);
    out.extend_from_slice(exp);
}

/// Appends an unsigned integer in decimal.
#[inline]
pub fn push_u64(out: &mut Vec<u8>, n: u64) {
    let mut b = itoa::Buffer::new();
    out.extend_from_slice(b.format(n).as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(x: f64, d: u32) -> String {
        let mut b = Vec::new();
        push_fixed(&mut b, x, d);
        String::from_utf8(b).unwrap()
    }

    fn sig(x: f64) -> String {
        let mut b = Vec::new();
        push_significant(&mut b, x);
        String::from_utf8(b).unwrap()
    }

    /// The exact decimal expansion of `x` rounded to `d` decimals, ties away from zero, by
    /// string arithmetic on Rust's exact expansion (independent of the code under test).
    fn reference_fixed(x: f64, d: usize) -> String {
        // Rust prints the exact binary value when asked for enough digits.
        let exact = format!("{:.1100}", x.abs());
        let (int, frac) = exact.split_once('.').unwrap();
        let mut digits: Vec<u8> = int.bytes().chain(frac.bytes().take(d)).collect();
        let rest = &frac.as_bytes()[d..];
        // Half or more: away from zero.
        let round_up = rest.first().is_some_and(|&c| c >= b'5');
        if round_up {
            let mut i = digits.len();
            loop {
                if i == 0 {
                    digits.insert(0, b'1');
                    break;
                }
                i -= 1;
                if digits[i] == b'9' {
                    digits[i] = b'0';
                } else {
                    digits[i] += 1;
                    break;
                }
            }
        }
        let s = String::from_utf8(digits).unwrap();
        let (i, f) = s.split_at(s.len() - d);
        let i = i.trim_start_matches('0');
        let i = if i.is_empty() { "0" } else { i };
        let body = if d > 0 {
            format!("{i}.{f}")
        } else {
            i.to_string()
        };
        let zero = body.bytes().all(|c| c == b'0' || c == b'.');
        if x < 0.0 && !zero {
            format!("-{body}")
        } else {
            body
        }
    }

    #[test]
    fn fixed_point_is_correctly_rounded() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for i in 0..200_000 {
            let bits = next();
            // Magnitudes from 1e-12 to 1e9, both signs.
            let mant = (bits >> 11) as f64 / (1u64 << 53) as f64;
            let exp = (bits % 22) as i32 - 12;
            let x = if bits & 1 == 0 { 1.0 } else { -1.0 } * mant * 10f64.powi(exp);
            let d = [0, 3, 6, 9][i % 4];
            let ours = fixed(x, d);
            assert_eq!(ours, reference_fixed(x, d as usize), "{x:e} to {d}");
            // Rust's own exact formatting agrees (random values are never exact ties), but for
            // the sign of a value rounding to 0.
            let std = format!("{x:.*}", d as usize);
            assert_eq!(
                ours,
                std.strip_prefix('-').filter(|z| ours == *z).unwrap_or(&std)
            );
        }
    }

    #[test]
    fn fixed_point_near_ties_and_exact_ties() {
        // Exact ties (dyadic values half-way at the last decimal) round away from zero (Rust's
        // formatting rounds them to even).
        assert_eq!(fixed(0.0078125, 6), "0.007813");
        assert_eq!(fixed(-0.0078125, 6), "-0.007813");
        assert_eq!(fixed(0.0234375, 6), "0.023438");
        assert_eq!(fixed(2.5, 0), "3");
        assert_eq!(fixed(3.5, 0), "4");
        assert_eq!(fixed(0.125, 2), "0.13");
        assert_eq!(fixed(87.783203125, 8), "87.78320313");
        // Just below and above a half-way point, one ulp away.
        for x in [0.0078125f64, 1.0000005, 123.4565, 0.0000005, 2.675] {
            for y in [
                f64::from_bits(x.to_bits() - 1),
                f64::from_bits(x.to_bits() + 1),
                x,
            ] {
                for d in [2, 3, 6, 7] {
                    assert_eq!(fixed(y, d), reference_fixed(y, d as usize), "{y:e} {d}");
                }
            }
        }
        assert_eq!(fixed(-0.000_000_4, 6), "0.000000");
        assert_eq!(fixed(2.5, 2), "2.50");
        assert_eq!(fixed(-12.345_678, 3), "-12.346");
        assert_eq!(fixed(0.0, 6), "0.000000");
        assert_eq!(fixed(-0.0, 6), "0.000000");
        assert_eq!(fixed(999_999_999.9999999, 6), "1000000000.000000");
        assert_eq!(fixed(f64::NAN, 3), "NaN");
        assert_eq!(fixed(f64::INFINITY, 3), "inf");
        assert_eq!(fixed(1e300, 2), format!("{:.2}", 1e300));
        // Beyond the fast path (> 15 digits before the rounding position): exact digits.
        assert_eq!(
            fixed(12_345_678.123_456_79, 9),
            format!("{:.9}", 12_345_678.123_456_79)
        );
    }

    #[test]
    fn significant_digits_are_correctly_rounded() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let mant = 1.0 + (state >> 11) as f64 / (1u64 << 53) as f64 * 9.0;
            let exp = (state % 18) as i32 - 3;
            let x = if state & 1 == 0 { 1.0 } else { -1.0 } * mant * 10f64.powi(exp);
            let a = x.abs();
            if !(1e-3..1e15).contains(&a) {
                continue;
            }
            // Digits before the point, from the exact expansion's length.
            let int_digits = format!("{:.0}", a.trunc()).trim_start_matches('0').len() as i32;
            let e = if a >= 1.0 {
                int_digits
            } else {
                // Leading zeros after the point, negated.
                let exact = format!("{a:.30}");
                -(exact[2..].bytes().take_while(|&c| c == b'0').count() as i32)
            };
            let d = (SIGNIFICANT_DIGITS - e).max(0) as usize;
            let r = reference_fixed(x, d);
            let want = if r.contains('.') {
                r.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                r
            };
            assert_eq!(sig(x), want, "{x:e}");
        }
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(0.0), "0");
        assert_eq!(sig(246.329), "246.329");
        assert_eq!(sig(-0.0517), "-0.0517");
        assert_eq!(sig(1.0 / 3.0), "0.333333333333");
        assert_eq!(sig(2.0 / 3.0 * 1000.0), "666.666666667");
        assert_eq!(sig(999.999_999_999_9), "1000");
        assert_eq!(sig(-1e-4), "-1e-4");
        assert_eq!(sig(1.5e-4), "1.5e-4");
        assert_eq!(sig(2.5e15), "2.5e15");
        assert_eq!(sig(123_456_789_012_345.0), "123456789012345");
        assert_eq!(sig(f64::NAN), "NaN");
        assert_eq!(sig(0.001), "0.001");
        // From 10^12 to 10^15 every integer digit is kept (no exponent below 10^15); an exact
        // tie goes away from zero.
        assert_eq!(sig(1e14 + 0.5), "100000000000001");
        assert_eq!(sig(-388.4306640625), "-388.430664063");
        // Every value read back within half a unit of the 12th digit.
        let mut x = 1.234_567_890_123_456e-3;
        while x < 1e15 {
            let s = sig(x);
            let back: f64 = s.parse().unwrap();
            assert!((back - x).abs() <= x * 5e-12, "{x} {s}");
            x *= 1.618;
        }
    }

    #[test]
    fn integers() {
        let mut b = Vec::new();
        for n in [0u64, 7, 10, 99, 100, 12_345, u64::MAX] {
            b.clear();
            push_u64(&mut b, n);
            assert_eq!(String::from_utf8(b.clone()).unwrap(), n.to_string());
        }
    }
}
