//! What a file's first bytes say it is, for messages: a C3D renamed `.trc`, a PNG renamed
//! `.c3d`, a text file given as a trial. The readers call [`sniff`] when a file does not start
//! as its extension's format says, so that the error names what the file looks like instead of
//! printing its binary bytes or blaming a damaged export.
//!
//! The signatures are the formats' own magic numbers (PNG, JPEG, GIF, PDF, ZIP — which covers
//! XLSX and DOCX —, gzip, the HDF5 and MAT-file headers labs meet); C3D is recognised by its
//! header (the key 0x50 in byte 2, binary in its first kilobyte) and a parameter section whose
//! fourth byte is a processor type (83–86), or, for a file too short to hold one, by the
//! header alone.

/// What a file looks like from its first bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Content {
    /// A C3D file (its first two bytes).
    C3d([u8; 2]),
    /// A TRC file (text starting with `PathFileType`).
    Trc,
    /// A file of another known binary format: its name ("a PNG image", "a ZIP archive"...).
    Known(&'static str),
    /// Text (UTF-8 without control characters other than tab, newline and carriage return,
    /// in its first kilobyte).
    Text,
    /// An empty file.
    Empty,
    /// Binary of no format known here: its first bytes.
    Binary(Vec<u8>),
}

impl Content {
    /// How a message names it: "a C3D file (bytes 0x02 0x50)", "a PNG image", "text"...
    pub fn describe(&self) -> String {
        match self {
            Content::C3d(b) => format!("a C3D file (bytes 0x{:02x} 0x{:02x})", b[0], b[1]),
            Content::Trc => "a TRC file (text starting with PathFileType)".into(),
            Content::Known(name) => (*name).into(),
            Content::Text => "text".into(),
            Content::Empty => "nothing (the file is empty)".into(),
            Content::Binary(b) => {
                let hex: Vec<String> = b.iter().map(|x| format!("0x{x:02x}")).collect();
                format!("binary data of no known format (bytes {})", hex.join(" "))
            }
        }
    }
}

/// Magic numbers of formats a trial is mistaken for.
const SIGNATURES: &[(&[u8], &str)] = &[
    (b"\x89PNG\r\n\x1a\n", "a PNG image"),
    (b"\xff\xd8\xff", "a JPEG image"),
    (b"GIF87a", "a GIF image"),
    (b"GIF89a", "a GIF image"),
    (b"%PDF", "a PDF document"),
    (b"PK\x03\x04", "a ZIP archive (or an Office document)"),
    (b"\x1f\x8b", "a gzip-compressed file"),
    (b"\x89HDF\r\n\x1a\n", "an HDF5 file"),
    (b"MATLAB 5.0 MAT-file", "a MATLAB MAT-file"),
    (b"RIFF", "a RIFF file (WAV or AVI)"),
];

/// What `bytes` (a file's beginning; a kilobyte is enough) look like.
pub fn sniff(bytes: &[u8]) -> Content {
    if bytes.is_empty() {
        return Content::Empty;
    }
    for (magic, name) in SIGNATURES {
        if bytes.starts_with(magic) {
            return Content::Known(name);
        }
    }
    let head = &bytes[..bytes.len().min(1024)];
    if is_text(head) {
        let trimmed = head.strip_prefix(b"\xef\xbb\xbf").unwrap_or(head);
        if trimmed.len() >= 12 && trimmed[..12].eq_ignore_ascii_case(b"PathFileType") {
            return Content::Trc;
        }
        return Content::Text;
    }
    if looks_like_c3d(bytes) {
        return Content::C3d([bytes[0], bytes[1]]);
    }
    Content::Binary(bytes[..bytes.len().min(4)].to_vec())
}

/// A C3D header: the key 0x50 in byte 2; when the file holds the parameter section's start
/// (block byte 1), its processor byte is 83–86.
/// A header that points before itself (byte 1 below 2) still counts: the reader names that
/// damage.
fn looks_like_c3d(bytes: &[u8]) -> bool {
    if bytes.len() < 2 || bytes[1] != 0x50 {
        return false;
    }
    if bytes[0] < 2 {
        return true;
    }
    let pstart = (bytes[0] as usize - 1) * 512;
    match bytes.get(pstart + 3) {
        Some(p) => (83..=86).contains(p),
        None => true,
    }
}

/// UTF-8 without control characters other than tab, line feed, carriage return and form feed.
/// A multi-byte character cut at the end of `head` still counts as text.
fn is_text(head: &[u8]) -> bool {
    let valid = match std::str::from_utf8(head) {
        Ok(s) => s,
        Err(e) if e.error_len().is_none() => {
            // Cut inside a character at the end of the excerpt.
            std::str::from_utf8(&head[..e.valid_up_to()]).unwrap_or("")
        }
        Err(_) => return false,
    };
    !valid.is_empty()
        && valid
            .chars()
            .all(|c| !c.is_control() || matches!(c, '\t' | '\n' | '\r' | '\x0c'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recognises_what_trials_are_mistaken_for() {
        assert_eq!(
            sniff(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR"),
            Content::Known("a PNG image")
        );
        assert_eq!(sniff(b"hello\nworld\n"), Content::Text);
        assert_eq!(sniff(b"PathFileType\t4\t(X/Y/Z)\tx.trc\n"), Content::Trc);
        assert_eq!(sniff(b""), Content::Empty);
        let mut c3d = vec![0u8; 1024];
        c3d[0] = 2;
        c3d[1] = 0x50;
        c3d[512 + 3] = 84;
        assert_eq!(sniff(&c3d), Content::C3d([2, 0x50]));
        c3d[512 + 3] = 7;
        assert!(matches!(sniff(&c3d), Content::Binary(_)));
        assert_eq!(
            sniff(&[0, 1, 2, 3, 4]).describe(),
            "binary data of no known format (bytes 0x00 0x01 0x02 0x03)"
        );
    }
}
