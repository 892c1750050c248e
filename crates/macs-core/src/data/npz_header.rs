//! A guard against NPY headers that declare more data than the file holds.
//!
//! The NPY reader allocates the declared size of an array before it reads the data, so a single
//! corrupt or hostile header could ask for terabytes, and a failed allocation aborts the process
//! instead of returning an error. This check runs over the raw bytes first.

use ndarray_npy::npy::header::Header;

use super::error::DataError;

/// Refuses archives in which an array header declares more elements than the file has bytes,
/// or a header longer than the rest of the file. Every reader of untrusted NPZ bytes runs it
/// before `ndarray_npy::NpzReader` sees them.
///
/// This build reads stored (uncompressed) members only, so every header appears verbatim in
/// the bytes, and each element of a genuine array takes at least one byte of them.
///
/// # Errors
///
/// [`DataError::Oversized`], naming the declared shape or header length.
pub fn check_declared_sizes(bytes: &[u8]) -> Result<(), DataError> {
    const MAGIC: &[u8] = b"\x93NUMPY";
    let oversized = |declared: String| DataError::Oversized {
        declared,
        file_bytes: bytes.len(),
    };
    let starts = bytes
        .windows(MAGIC.len())
        .enumerate()
        .filter(|(_, w)| *w == MAGIC);
    for (start, _) in starts {
        let rest = &bytes[start + MAGIC.len()..];
        // Version 1 has a 2-byte header length, versions 2 and 3 a 4-byte one.
        let header_len = match rest {
            [1, _, a, b, ..] => u16::from_le_bytes([*a, *b]) as usize,
            [2 | 3, _, a, b, c, d, ..] => u32::from_le_bytes([*a, *b, *c, *d]) as usize,
            _ => continue,
        };
        if header_len > rest.len() {
            return Err(oversized(format!("a {header_len}-byte header")));
        }
        let Ok(header) = Header::from_reader(&mut &bytes[start..]) else {
            continue; // not a header after all, or a broken one the reader will report
        };
        let elements = header
            .shape
            .iter()
            .try_fold(1usize, |n, &d| n.checked_mul(d));
        if elements.is_none_or(|n| n > bytes.len()) {
            return Err(oversized(format!("shape {:?}", header.shape)));
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::Clip;
    use super::*;

    #[test]
    fn a_header_declaring_terabytes_is_refused_before_allocating() {
        let mut bytes = Clip::example(12, 9).unwrap().to_npz_bytes().unwrap();
        // Rewrite the header of a 12-frame member in place, eating into its space padding.
        let at = bytes.windows(5).position(|w| w == b"(12,)").unwrap();
        let end = at + bytes[at..].iter().position(|&b| b == b'\n').unwrap();
        let header = String::from_utf8(bytes[at..end].to_vec()).unwrap();
        let huge = header.replacen("(12,)", "(1000000000000,)", 1);
        let huge = format!("{:<width$}", huge.trim_end(), width = end - at);
        assert_eq!(
            huge.len(),
            end - at,
            "not enough header padding for the test"
        );
        bytes[at..end].copy_from_slice(huge.as_bytes());
        assert!(matches!(
            Clip::from_npz_bytes(&bytes).unwrap_err(),
            DataError::Oversized { .. }
        ));
        // A version-2 header claiming to be 4 GiB long.
        let mut bytes = Clip::example(12, 9).unwrap().to_npz_bytes().unwrap();
        let at = bytes.windows(6).position(|w| w == b"\x93NUMPY").unwrap();
        bytes[at + 6..at + 12].copy_from_slice(&[2, 0, 0xff, 0xff, 0xff, 0xff]);
        assert!(matches!(
            check_declared_sizes(&bytes),
            Err(DataError::Oversized { declared, .. }) if declared.contains("header")
        ));
    }
}
