//! The C3D header (the file's first 512-byte block) and the number encodings of the three
//! processor types.
//!
//! A C3D file is a sequence of 512-byte blocks: the header, the parameter section (starting at
//! the block the header's first byte names), then the data section. Every number in the file is
//! written in the byte order and float format of the processor that wrote it, which the fourth
//! byte of the parameter section names: 84 Intel (little-endian, IEEE floats), 85 DEC
//! (little-endian integers, VAX F-floats), 86 SGI/MIPS (big-endian, IEEE floats).
//!
//! Header layout, in 16-bit words counted from 1: 1 parameter block and key 0x50, 2 number of
//! points, 3 analog values per frame (channels × samples), 4 first frame, 5 last frame,
//! 6 maximum interpolation gap, 7–8 scale factor (float; negative = float storage),
//! 9 first block of the data, 10 analog samples per frame, 11–12 frame rate (float),
//! 150 0x3039 when 4-character event labels are present, 151 number of events (at most 18),
//! 153–188 event times (floats, s), 189–197 event display flags (bytes),
//! 199–234 event labels (4 characters each).

/// How a C3D file encodes its numbers: the processor type of the parameter section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Processor {
    /// Intel (code 84): little-endian integers, IEEE 754 floats.
    Intel,
    /// DEC (code 85): little-endian integers, DEC/VAX F-floats.
    Dec,
    /// SGI/MIPS (code 86): big-endian integers and IEEE 754 floats.
    Mips,
}

impl Processor {
    /// The processor named by the parameter section's code (84, 85 or 86).
    pub fn from_code(code: u8) -> Option<Processor> {
        match code {
            84 => Some(Processor::Intel),
            85 => Some(Processor::Dec),
            86 => Some(Processor::Mips),
            _ => None,
        }
    }

    /// The parameter section's code of this processor.
    pub fn code(self) -> u8 {
        match self {
            Processor::Intel => 84,
            Processor::Dec => 85,
            Processor::Mips => 86,
        }
    }

    /// A signed 16-bit integer.
    #[inline(always)]
    pub fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Processor::Mips => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        }
    }

    /// An unsigned 16-bit integer.
    #[inline(always)]
    pub fn u16(self, b: [u8; 2]) -> u16 {
        self.i16(b) as u16
    }

    /// A 32-bit float.
    #[inline(always)]
    pub fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            Processor::Dec => dec_f32(b),
        }
    }

    /// Encodes a signed 16-bit integer.
    pub fn i16_bytes(self, v: i16) -> [u8; 2] {
        match self {
            Processor::Mips => v.to_be_bytes(),
            _ => v.to_le_bytes(),
        }
    }

    /// Encodes a 32-bit float.
    pub fn f32_bytes(self, v: f32) -> [u8; 4] {
        match self {
            Processor::Intel => v.to_le_bytes(),
            Processor::Mips => v.to_be_bytes(),
            Processor::Dec => dec_f32_bytes(v),
        }
    }

    /// Whether the float in these four bytes has its sign bit set (for DEC, the sign bit sits
    /// in the second byte; for all three, this is the sign of the 16-bit word holding the
    /// float's high half).
    #[inline(always)]
    pub fn f32_sign(self, b: [u8; 4]) -> bool {
        match self {
            Processor::Intel => b[3] & 0x80 != 0,
            Processor::Dec => b[1] & 0x80 != 0,
            Processor::Mips => b[0] & 0x80 != 0,
        }
    }
}

/// Decodes a DEC (VAX) F-float stored as two little-endian 16-bit words, the first holding
/// sign, exponent and high fraction. Its value is `0.1f × 2^(e-128)`, a quarter of the IEEE
/// float with the same bits once the words are swapped. Exponent 0 is zero (or, with the sign
/// set, a reserved operand, read here as zero too).
#[inline(always)]
pub fn dec_f32(b: [u8; 4]) -> f32 {
    let bits = u32::from_le_bytes([b[2], b[3], b[0], b[1]]);
    if (bits >> 23) & 0xff == 0 {
        0.0
    } else {
        f32::from_bits(bits) / 4.0
    }
}

/// Encodes a float as a DEC F-float (the inverse of [`dec_f32`] for normal values); used by
/// the tests to build DEC files.
pub fn dec_f32_bytes(v: f32) -> [u8; 4] {
    if v == 0.0 || !v.is_finite() {
        return [0; 4];
    }
    let bits = (v * 4.0).to_bits();
    let le = bits.to_le_bytes();
    [le[2], le[3], le[0], le[1]]
}

/// An event stored in the header (at most 18 of them, 4-character labels).
#[derive(Debug, Clone, PartialEq)]
pub struct HeaderEvent {
    /// Label, trimmed.
    pub label: String,
    /// Time, seconds.
    pub time_s: f64,
    /// Display flag (the header's byte: 0 = off).
    pub display: bool,
}

/// The header block of a C3D file, as read.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// First block (1-based) of the parameter section.
    pub parameter_block: u8,
    /// Number of points (word 2).
    pub points: u16,
    /// Analog values per frame: channels × samples per frame (word 3).
    pub analog_values_per_frame: u16,
    /// First frame number (word 4).
    pub first_frame: u16,
    /// Last frame number (word 5).
    pub last_frame: u16,
    /// Maximum interpolation gap (word 6).
    pub max_gap: u16,
    /// Point scale factor (words 7–8): negative for float storage.
    pub scale: f32,
    /// First block (1-based) of the data section (word 9).
    pub data_start_block: u16,
    /// Analog samples per frame per channel (word 10).
    pub analog_samples_per_frame: u16,
    /// Point rate, Hz (words 11–12).
    pub rate: f32,
    /// Events stored in the header.
    pub events: Vec<HeaderEvent>,
}

/// Size of a C3D block, bytes.
pub const BLOCK: usize = 512;

impl Header {
    /// Decodes the first 512 bytes with the numbers of `p`.
    pub fn parse(block: &[u8; BLOCK], p: Processor) -> Header {
        let w = |i: usize| p.u16([block[2 * (i - 1)], block[2 * (i - 1) + 1]]);
        let f = |i: usize| {
            let o = 2 * (i - 1);
            p.f32([block[o], block[o + 1], block[o + 2], block[o + 3]])
        };
        let mut events = Vec::new();
        // Word 151 counts the events; the times and labels are there whether or not word 150
        // holds the 0x3039 key, which many writers leave at zero.
        let n_events = (w(151) as usize).min(18);
        for i in 0..n_events {
            let time = f(153 + 2 * i);
            let lo = 2 * (199 - 1) + 4 * i;
            let label = trim_c3d_string(&block[lo..lo + 4]);
            let display = block[2 * (189 - 1) + i] != 0;
            if time.is_finite() {
                events.push(HeaderEvent {
                    label,
                    time_s: time as f64,
                    display,
                });
            }
        }
        Header {
            parameter_block: block[0],
            points: w(2),
            analog_values_per_frame: w(3),
            first_frame: w(4),
            last_frame: w(5),
            max_gap: w(6),
            scale: f(7),
            data_start_block: w(9),
            analog_samples_per_frame: w(10),
            rate: f(11),
            events,
        }
    }

    /// Encodes the header, Intel byte order (events: at most 18, labels cut to 4 bytes).
    pub fn to_intel_bytes(&self) -> [u8; BLOCK] {
        self.to_bytes(Processor::Intel)
    }

    /// Encodes the header with the numbers of `p`.
    pub fn to_bytes(&self, p: Processor) -> [u8; BLOCK] {
        let mut b = [0u8; BLOCK];
        let put_w = |b: &mut [u8; BLOCK], i: usize, v: u16| {
            b[2 * (i - 1)..2 * (i - 1) + 2].copy_from_slice(&p.i16_bytes(v as i16))
        };
        b[0] = self.parameter_block;
        b[1] = 0x50;
        put_w(&mut b, 2, self.points);
        put_w(&mut b, 3, self.analog_values_per_frame);
        put_w(&mut b, 4, self.first_frame);
        put_w(&mut b, 5, self.last_frame);
        put_w(&mut b, 6, self.max_gap);
        b[12..16].copy_from_slice(&p.f32_bytes(self.scale));
        put_w(&mut b, 9, self.data_start_block);
        put_w(&mut b, 10, self.analog_samples_per_frame);
        b[20..24].copy_from_slice(&p.f32_bytes(self.rate));
        let n = self.events.len().min(18);
        if n > 0 {
            put_w(&mut b, 150, 0x3039);
            put_w(&mut b, 151, n as u16);
            for (i, e) in self.events.iter().take(18).enumerate() {
                let o = 2 * (153 - 1) + 4 * i;
                b[o..o + 4].copy_from_slice(&p.f32_bytes(e.time_s as f32));
                b[2 * (189 - 1) + i] = u8::from(e.display);
                let lo = 2 * (199 - 1) + 4 * i;
                let mut label = [b' '; 4];
                for (d, s) in label.iter_mut().zip(e.label.bytes()) {
                    *d = s;
                }
                b[lo..lo + 4].copy_from_slice(&label);
            }
        }
        b
    }
}

/// A C3D string: bytes up to the first NUL, trailing spaces removed, non-ASCII bytes read as
/// Latin-1 (C3D predates UTF-8; valid UTF-8 is kept as such).
pub fn trim_c3d_string(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&c| c == 0).unwrap_or(bytes.len());
    let mut s = &bytes[..end];
    while let [rest @ .., last] = s {
        if *last == b' ' || *last == 0 {
            s = rest;
        } else {
            break;
        }
    }
    match std::str::from_utf8(s) {
        Ok(t) => t.to_string(),
        Err(_) => s.iter().map(|&c| c as char).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dec_floats_are_a_quarter_of_the_swapped_ieee_bits() {
        // 1.0 as a DEC F-float: sign 0, exponent 129, fraction 0 -> words 0x4080, 0x0000.
        assert_eq!(dec_f32([0x80, 0x40, 0x00, 0x00]), 1.0);
        // -2.5: IEEE 0xC0200000 -> DEC exponent + 2: 0xC1200000, words swapped.
        assert_eq!(dec_f32([0x20, 0xC1, 0x00, 0x00]), -2.5);
        assert_eq!(dec_f32([0, 0, 0, 0]), 0.0);
        for v in [1234.5678_f32, -0.001, 3.0e7, -7.25] {
            assert_eq!(dec_f32(dec_f32_bytes(v)), v);
        }
        assert!(Processor::Dec.f32_sign(dec_f32_bytes(-1.0)));
        assert!(!Processor::Dec.f32_sign(dec_f32_bytes(1.0)));
    }

    #[test]
    fn mips_is_big_endian() {
        assert_eq!(Processor::Mips.i16([0x01, 0x02]), 0x0102);
        assert_eq!(Processor::Intel.i16([0x01, 0x02]), 0x0201);
        assert_eq!(Processor::Mips.f32(1.5f32.to_be_bytes()), 1.5);
        assert!(Processor::Mips.f32_sign((-1.0f32).to_be_bytes()));
    }

    #[test]
    fn strings_are_trimmed_of_spaces_and_nuls() {
        assert_eq!(trim_c3d_string(b"LASI    "), "LASI");
        assert_eq!(trim_c3d_string(b"RHEE\0\0xx"), "RHEE");
        assert_eq!(trim_c3d_string(b" A B "), " A B");
        assert_eq!(trim_c3d_string(b"\xe9t\xe9"), "été");
    }

    #[test]
    fn header_round_trips() {
        let h = Header {
            parameter_block: 2,
            points: 3,
            analog_values_per_frame: 20,
            first_frame: 7,
            last_frame: 106,
            max_gap: 10,
            scale: -0.1,
            data_start_block: 5,
            analog_samples_per_frame: 10,
            rate: 100.0,
            events: vec![HeaderEvent {
                label: "RHS".into(),
                time_s: 0.5,
                display: true,
            }],
        };
        for p in [Processor::Intel, Processor::Dec, Processor::Mips] {
            let b = h.to_bytes(p);
            assert_eq!(Header::parse(&b, p), h, "{p:?}");
        }
    }
}
