//! The frame of a serialized FMU state, the same for every FMU of the
//! workspace:
//!
//! ```text
//! magic: 4 bytes | format version: u16 | GUID length: u16 | GUID | payload length: u32 | payload | CRC-32: u32
//! ```
//!
//! all little-endian, the CRC-32 over everything before it. The FMU writes
//! and reads its own payload with a [`Writer`] and a [`Reader`]; reading
//! checks the frame first, so that truncated, corrupted or foreign bytes are
//! refused before the payload is looked at.

/// What a serialized state of one FMU is framed with.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// The first four bytes, which say whose state it is.
    pub magic: &'static [u8; 4],
    /// The version of the payload's layout.
    pub version: u16,
    /// The FMU's GUID (instantiation token).
    pub guid: &'static str,
    /// The payload's length: the same for every state of the FMU.
    pub payload_size: usize,
}

impl Frame {
    /// The number of bytes a framed state takes.
    pub fn size(&self) -> usize {
        self.magic.len() + 2 + 2 + self.guid.len() + 4 + self.payload_size + 4
    }

    /// Writes the frame, with the payload that `payload` writes, into
    /// `out`, which must be [`Frame::size`] bytes long.
    pub fn write(&self, out: &mut [u8], payload: impl FnOnce(&mut Writer)) -> Result<(), String> {
        let size = self.size();
        if out.len() != size {
            return Err(format!(
                "the buffer holds {} bytes, but a serialized state takes {size}, the size the FMU reports for it",
                out.len()
            ));
        }
        let guid_length = u16::try_from(self.guid.len()).map_err(|_| "the GUID is too long")?;
        let payload_length =
            u32::try_from(self.payload_size).map_err(|_| "the payload is too long")?;
        let mut w = Writer { out, at: 0 };
        w.bytes(self.magic);
        w.bytes(&self.version.to_le_bytes());
        w.bytes(&guid_length.to_le_bytes());
        w.bytes(self.guid.as_bytes());
        w.bytes(&payload_length.to_le_bytes());
        payload(&mut w);
        let checksum = crc32fast::hash(&w.out[..w.at]);
        w.bytes(&checksum.to_le_bytes());
        debug_assert_eq!(w.at, size);
        Ok(())
    }

    /// Checks the frame of `bytes` and reads its payload with `payload`.
    pub fn read<T>(
        &self,
        bytes: &[u8],
        payload: impl FnOnce(&mut Reader) -> Result<T, String>,
    ) -> Result<T, String> {
        let size = self.size();
        if bytes.len() != size {
            return Err(format!(
                "a serialized state of this FMU has {size} bytes, these are {}",
                bytes.len()
            ));
        }
        let (body, checksum) = bytes.split_at(size - 4);
        let mut r = Reader { bytes: body, at: 0 };
        if r.take(4)? != self.magic {
            return Err("these bytes are not a serialized state of this FMU".into());
        }
        let version = u16::from_le_bytes(r.array()?);
        if version != self.version {
            return Err(format!(
                "the state has format version {version}; this FMU reads version {}",
                self.version
            ));
        }
        let guid_length = usize::from(u16::from_le_bytes(r.array()?));
        if r.take(guid_length)? != self.guid.as_bytes() {
            return Err(format!(
                "the state belongs to another FMU; this one's GUID is {}",
                self.guid
            ));
        }
        if u32::from_le_bytes(r.array()?) as usize != self.payload_size {
            return Err("the state's payload length does not match this FMU's".into());
        }
        if u32::from_le_bytes(checksum.try_into().map_err(|_| "no checksum")?)
            != crc32fast::hash(body)
        {
            return Err(
                "the state's checksum does not match its contents: the bytes are corrupted".into(),
            );
        }
        payload(&mut r)
    }
}

/// Writes a payload: bytes, one after the other, into a buffer of the size
/// the frame computed.
#[derive(Debug)]
pub struct Writer<'a> {
    out: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    /// Appends `bytes`.
    pub fn bytes(&mut self, bytes: &[u8]) {
        self.out[self.at..self.at + bytes.len()].copy_from_slice(bytes);
        self.at += bytes.len();
    }

    /// Appends a flag as one byte, 0 or 1.
    pub fn flag(&mut self, value: bool) {
        self.bytes(&[u8::from(value)]);
    }

    /// Appends an `f64`, little-endian.
    pub fn f64(&mut self, value: f64) {
        self.bytes(&value.to_le_bytes());
    }

    /// Appends an `i32`, little-endian.
    pub fn i32(&mut self, value: i32) {
        self.bytes(&value.to_le_bytes());
    }
}

/// Reads a payload, refusing to read past its end.
#[derive(Debug)]
pub struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&end| end <= self.bytes.len());
        let end = end.ok_or("the state ends too early")?;
        let taken = &self.bytes[self.at..end];
        self.at = end;
        Ok(taken)
    }

    /// The next `N` bytes, as an array.
    pub fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        self.take(N)?
            .try_into()
            .map_err(|_| "the state ends too early".to_owned())
    }

    /// The next byte.
    pub fn byte(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }

    /// The next `f64`.
    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.array()?))
    }

    /// The next `i32`.
    pub fn i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.array()?))
    }

    /// The next flag, a byte that must be 0 or 1.
    pub fn flag(&mut self) -> Result<bool, String> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err("the state holds a flag that is neither 0 nor 1".into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FRAME: Frame = Frame {
        magic: b"TEST",
        version: 7,
        guid: "{guid}",
        payload_size: 8 + 4 + 1,
    };

    fn framed(x: f64, n: i32, on: bool) -> Vec<u8> {
        let mut bytes = vec![0; FRAME.size()];
        FRAME
            .write(&mut bytes, |w| {
                w.f64(x);
                w.i32(n);
                w.flag(on);
            })
            .unwrap();
        bytes
    }

    fn payload(r: &mut Reader) -> Result<(f64, i32, bool), String> {
        Ok((r.f64()?, r.i32()?, r.flag()?))
    }

    #[test]
    fn the_frame_is_laid_out_as_documented_and_reads_back() {
        let bytes = framed(1.5, -3, true);
        assert_eq!(bytes.len(), 4 + 2 + 2 + 6 + 4 + 13 + 4);
        assert_eq!(&bytes[..4], b"TEST");
        assert_eq!(&bytes[4..8], &[7, 0, 6, 0]);
        assert_eq!(&bytes[8..14], b"{guid}");
        assert_eq!(&bytes[14..18], &[13, 0, 0, 0]);
        assert_eq!(&bytes[18..26], &1.5f64.to_le_bytes());
        let crc = crc32fast::hash(&bytes[..bytes.len() - 4]);
        assert_eq!(&bytes[bytes.len() - 4..], &crc.to_le_bytes());
        assert_eq!(FRAME.read(&bytes, payload), Ok((1.5, -3, true)));
    }

    #[test]
    fn every_truncation_and_every_single_bit_flip_is_refused() {
        let bytes = framed(2.0, 9, false);
        for length in 0..bytes.len() {
            assert!(FRAME.read(&bytes[..length], payload).is_err(), "{length}");
        }
        for bit in 0..bytes.len() * 8 {
            let mut flipped = bytes.clone();
            flipped[bit / 8] ^= 1 << (bit % 8);
            assert!(FRAME.read(&flipped, payload).is_err(), "bit {bit}");
        }
    }

    #[test]
    fn a_state_of_another_fmu_or_version_is_refused_naming_what_differs() {
        let bytes = framed(0.0, 0, false);
        let other_guid = Frame {
            guid: "{other}",
            ..FRAME
        };
        let message = other_guid.read(&bytes, payload).unwrap_err();
        assert!(message.contains("bytes"), "{message}");
        let other_version = Frame {
            version: 8,
            ..FRAME
        };
        let message = other_version.read(&bytes, payload).unwrap_err();
        assert!(message.contains("format version 7"), "{message}");
        let mut small = vec![0; 3];
        let message = FRAME.write(&mut small, |_| {}).unwrap_err();
        assert!(message.contains(&FRAME.size().to_string()), "{message}");
    }
}
