//! The size and SHA-256 of an input file ([`input_file`]), recorded in `summary.json` so that a
//! later `linkfit report` or `export` can refuse a trial replaced since the fit — even by one
//! of the same length.
//!
//! SHA-256 (the `sha2` crate, which uses the processor's SHA instructions where it has them)
//! rather than a faster non-cryptographic hash: anyone can check the recorded value with
//! `sha256sum`, and at 0.4–2 GB/s it costs less than reading the file does.

use std::io::Read;
use std::path::Path;

use linkfit_data::request::InputFile;
use sha2::{Digest, Sha256};

use crate::{Error, ErrorKind};

/// The size and SHA-256 of the file at `path`, read in 1 MiB pieces.
pub fn input_file(role: &str, path: &Path) -> Result<InputFile, Error> {
    let mut f = std::fs::File::open(path).map_err(|e| Error::new(path, ErrorKind::Os(e)))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut bytes = 0u64;
    loop {
        let n = f
            .read(&mut buf)
            .map_err(|e| Error::new(path, ErrorKind::Os(e)))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        bytes += n as u64;
    }
    let sha256 = hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    Ok(InputFile {
        role: role.into(),
        path: path.display().to_string(),
        bytes,
        sha256,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_known_content() {
        // FIPS 180-2's example "abc".
        let p = std::env::temp_dir().join(format!("linkfit-digest-{}", std::process::id()));
        std::fs::write(&p, b"abc").unwrap();
        let f = input_file("trial", &p).unwrap();
        std::fs::remove_file(&p).unwrap();
        assert_eq!(f.bytes, 3);
        assert_eq!(
            f.sha256,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
