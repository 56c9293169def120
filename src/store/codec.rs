//! Versioned binary encodings of the store's blobs: one version byte, then little-endian fields.
//! A decoder refuses a version it does not know instead of guessing.

use super::StoreError;
use crate::sensors::Scan;
use crate::vision::Signature;
use flate2::Compression;
use flate2::read::ZlibDecoder;
use flate2::write::ZlibEncoder;
use std::io::{Read, Write};

/// Version of the scan encoding: angle_min f64, increment f64, range_min f32, range_max f32,
/// n u32, then n ranges as f32 (NaN = no return).
pub const SCAN_V1: u8 = 1;
/// First signature encoding: n u32, then n f32 without the shape. Servers before v2 only
/// ever wrote it empty, so a v1 blob reads as "no signature" and a non-empty one is refused.
pub const SIGNATURE_V1: u8 = 1;
/// Signature encoding v2: the version byte alone for "no signature", else followed by the
/// signature's own encoding ([`Signature::to_bytes`]: its version, kind, bands, coeffs, f32
/// values).
pub const SIGNATURE_V2: u8 = 2;
/// Version of a grid chunk: zlib-compressed i8 cells, row-major.
pub const GRID_CHUNK_V1: u8 = 1;

/// Encodes a scan.
pub fn encode_scan(scan: &Scan) -> Vec<u8> {
    let mut out = Vec::with_capacity(29 + 4 * scan.len());
    out.push(SCAN_V1);
    out.extend_from_slice(&scan.angle_min_rad.to_le_bytes());
    out.extend_from_slice(&scan.angle_increment_rad.to_le_bytes());
    out.extend_from_slice(&scan.range_min_m.to_le_bytes());
    out.extend_from_slice(&scan.range_max_m.to_le_bytes());
    out.extend_from_slice(&(scan.len() as u32).to_le_bytes());
    for r in &scan.ranges_m {
        out.extend_from_slice(&r.unwrap_or(f32::NAN).to_le_bytes());
    }
    out
}

/// Decodes a scan written by [`encode_scan`].
pub fn decode_scan(blob: &[u8]) -> Result<Scan, StoreError> {
    let mut r = Reader::new("scan", blob, SCAN_V1)?;
    let angle_min_rad = r.f64()?;
    let angle_increment_rad = r.f64()?;
    let range_min_m = r.f32()?;
    let range_max_m = r.f32()?;
    let n = r.u32()? as usize;
    let mut ranges_m = Vec::with_capacity(n.min(blob.len() / 4));
    for _ in 0..n {
        let v = r.f32()?;
        ranges_m.push((!v.is_nan()).then_some(v));
    }
    r.finish()?;
    Ok(Scan {
        angle_min_rad,
        angle_increment_rad,
        range_min_m,
        range_max_m,
        ranges_m,
    })
}

/// Encodes a keyframe's place-recognition signature, or its absence, as v2.
pub fn encode_signature(signature: Option<&Signature>) -> Vec<u8> {
    let mut out = vec![SIGNATURE_V2];
    if let Some(sig) = signature {
        out.extend_from_slice(&sig.to_bytes());
    }
    out
}

/// Decodes a signature written by [`encode_signature`] (v2) or by an older server (v1, empty).
pub fn decode_signature(blob: &[u8]) -> Result<Option<Signature>, StoreError> {
    match blob.split_first() {
        Some((&SIGNATURE_V2, [])) => Ok(None),
        Some((&SIGNATURE_V2, body)) => Signature::from_bytes(body)
            .map(Some)
            .map_err(|e| StoreError::corrupt("signature", e.to_string())),
        Some((&SIGNATURE_V1, _)) => {
            let mut r = Reader::new("signature", blob, SIGNATURE_V1)?;
            let n = r.u32()?;
            r.finish()?;
            if n == 0 {
                Ok(None)
            } else {
                Err(StoreError::corrupt(
                    "signature",
                    format!("a v1 signature of {n} values has no shape"),
                ))
            }
        }
        Some((v, _)) => Err(StoreError::corrupt(
            "signature",
            format!("unknown encoding version {v}"),
        )),
        None => Err(StoreError::corrupt("signature", "empty blob")),
    }
}

/// Compresses one chunk of grid cells.
pub fn encode_grid_chunk(cells: &[i8]) -> Result<Vec<u8>, StoreError> {
    let mut enc = ZlibEncoder::new(vec![GRID_CHUNK_V1], Compression::fast());
    let bytes: Vec<u8> = cells.iter().map(|&c| c as u8).collect();
    enc.write_all(&bytes)
        .and_then(|_| enc.finish())
        .map_err(|e| StoreError::corrupt("grid", e.to_string()))
}

/// Decompresses a chunk written by [`encode_grid_chunk`], checking its cell count.
pub fn decode_grid_chunk(blob: &[u8], expected_cells: usize) -> Result<Vec<i8>, StoreError> {
    let (version, body) = blob
        .split_first()
        .ok_or_else(|| StoreError::corrupt("grid", "empty chunk"))?;
    if *version != GRID_CHUNK_V1 {
        return Err(StoreError::corrupt(
            "grid",
            format!("unknown encoding version {version}"),
        ));
    }
    let mut bytes = Vec::with_capacity(expected_cells);
    ZlibDecoder::new(body)
        .take(expected_cells as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| StoreError::corrupt("grid", e.to_string()))?;
    if bytes.len() != expected_cells {
        return Err(StoreError::corrupt(
            "grid",
            format!("chunk has {} cells, expected {expected_cells}", bytes.len()),
        ));
    }
    Ok(bytes.into_iter().map(|b| b as i8).collect())
}

/// A bounds-checked little-endian reader over a versioned blob.
struct Reader<'a> {
    what: &'static str,
    rest: &'a [u8],
}

impl<'a> Reader<'a> {
    fn new(what: &'static str, blob: &'a [u8], version: u8) -> Result<Self, StoreError> {
        match blob.split_first() {
            Some((v, rest)) if *v == version => Ok(Self { what, rest }),
            Some((v, _)) => Err(StoreError::corrupt(
                what,
                format!("unknown encoding version {v}"),
            )),
            None => Err(StoreError::corrupt(what, "empty blob")),
        }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], StoreError> {
        if self.rest.len() < N {
            return Err(StoreError::corrupt(self.what, "truncated"));
        }
        let (head, tail) = self.rest.split_at(N);
        self.rest = tail;
        let mut out = [0u8; N];
        out.copy_from_slice(head);
        Ok(out)
    }

    fn f64(&mut self) -> Result<f64, StoreError> {
        Ok(f64::from_le_bytes(self.take()?))
    }

    fn f32(&mut self) -> Result<f32, StoreError> {
        Ok(f32::from_le_bytes(self.take()?))
    }

    fn u32(&mut self) -> Result<u32, StoreError> {
        Ok(u32::from_le_bytes(self.take()?))
    }

    fn finish(self) -> Result<(), StoreError> {
        if self.rest.is_empty() {
            Ok(())
        } else {
            Err(StoreError::corrupt(self.what, "trailing bytes"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::signature;
    use super::*;

    #[test]
    fn scan_round_trips_with_missing_returns() {
        let scan = Scan::new(-0.5, 0.5, 0.25, 0.1, 8.0, &[1.0, 9.0, 2.5, 0.0, 7.9]).unwrap();
        let back = decode_scan(&encode_scan(&scan)).unwrap();
        assert_eq!(back, scan);
        assert_eq!(back.ranges_m[1], None);
    }

    #[test]
    fn signatures_round_trip_bit_identically_and_absence_too() {
        let sig = signature(1);
        assert!(!sig.is_blank());
        let blob = encode_signature(Some(&sig));
        assert_eq!(blob[0], SIGNATURE_V2);
        let back = decode_signature(&blob).unwrap().unwrap();
        let bits = |s: &Signature| s.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!((back.bands(), back.coeffs()), (sig.bands(), sig.coeffs()));
        assert_eq!(bits(&back), bits(&sig));
        assert_eq!(decode_signature(&encode_signature(None)).unwrap(), None);
    }

    #[test]
    fn signatures_refuse_truncation_unknown_versions_and_shapeless_v1() {
        let blob = encode_signature(Some(&signature(2)));
        assert!(decode_signature(&blob[..blob.len() - 1]).is_err());
        let mut v3 = blob.clone();
        v3[0] = 3;
        let err = decode_signature(&v3).unwrap_err().to_string();
        assert!(err.contains("version 3"), "{err}");
        assert!(decode_signature(&[]).is_err());
        // What servers before v2 wrote for every keyframe: v1, zero values.
        assert_eq!(decode_signature(&[SIGNATURE_V1, 0, 0, 0, 0]).unwrap(), None);
        let v1_values = [SIGNATURE_V1, 1, 0, 0, 0, 0, 0, 128, 63];
        assert!(decode_signature(&v1_values).is_err());
    }

    #[test]
    fn grid_chunks_round_trip_and_check_their_size() {
        let cells: Vec<i8> = (0..1000).map(|i| [-1, 0, 100][i % 3]).collect();
        let blob = encode_grid_chunk(&cells).unwrap();
        assert!(blob.len() < cells.len());
        assert_eq!(decode_grid_chunk(&blob, 1000).unwrap(), cells);
        assert!(decode_grid_chunk(&blob, 999).is_err());
        assert!(decode_grid_chunk(&blob, 1001).is_err());
    }
}
