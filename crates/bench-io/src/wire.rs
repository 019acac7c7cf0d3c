//! Writing bytes into a caller's buffer, shared by the Firmata and Dynamixel encoders.
//!
//! Encoders never allocate: they take `&mut [u8]`, write the message at its start and return
//! the length, or an [`EncodeError`] if the buffer is too small or a field does not fit the
//! wire format. On error the buffer's contents are unspecified.

/// Why a message could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The output buffer cannot hold the message.
    #[error(
        "the {capacity}-byte output buffer is too small for this message; pass a larger buffer"
    )]
    BufferTooSmall {
        /// The size of the buffer that was passed.
        capacity: usize,
    },
    /// A field's value does not fit its wire format (a 7-bit pin number, a 14-bit value, …).
    #[error("{field} = {value} does not fit the wire format; it must be in {min}..={max}")]
    OutOfRange {
        /// The field, as named in the protocol documents.
        field: &'static str,
        /// The value given.
        value: u32,
        /// The smallest value allowed.
        min: u32,
        /// The largest value the format can carry.
        max: u32,
    },
}

impl crate::error::Error for EncodeError {
    fn kind(&self) -> crate::ErrorKind {
        match self {
            Self::BufferTooSmall { .. } => crate::ErrorKind::Other,
            Self::OutOfRange { .. } => crate::ErrorKind::OutOfRange,
        }
    }
}

/// Checks that `value <= max`, naming the field otherwise.
pub(crate) fn check_max(field: &'static str, value: u32, max: u32) -> Result<(), EncodeError> {
    check_range(field, value, 0, max)
}

/// Checks that `min <= value <= max`, naming the field otherwise.
pub(crate) fn check_range(
    field: &'static str,
    value: u32,
    min: u32,
    max: u32,
) -> Result<(), EncodeError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(EncodeError::OutOfRange {
            field,
            value,
            min,
            max,
        })
    }
}

/// A cursor that appends bytes to a fixed buffer.
pub(crate) struct Writer<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl<'a> Writer<'a> {
    /// Starts writing at the beginning of `buf`.
    pub(crate) fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, len: 0 }
    }

    /// Appends one byte.
    pub(crate) fn push(&mut self, byte: u8) -> Result<(), EncodeError> {
        let capacity = self.buf.len();
        let slot = self
            .buf
            .get_mut(self.len)
            .ok_or(EncodeError::BufferTooSmall { capacity })?;
        *slot = byte;
        self.len += 1;
        Ok(())
    }

    /// Appends several bytes.
    pub(crate) fn extend(&mut self, bytes: &[u8]) -> Result<(), EncodeError> {
        bytes.iter().try_for_each(|&b| self.push(b))
    }

    /// Overwrites an already written byte (to patch a length field).
    pub(crate) fn set(&mut self, index: usize, byte: u8) -> Result<(), EncodeError> {
        let capacity = self.buf.len();
        match self.buf.get_mut(..self.len).and_then(|w| w.get_mut(index)) {
            Some(slot) => {
                *slot = byte;
                Ok(())
            }
            None => Err(EncodeError::BufferTooSmall { capacity }),
        }
    }

    /// The bytes written so far.
    pub(crate) fn written(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or_default()
    }

    /// How many bytes have been written.
    pub(crate) fn len(&self) -> usize {
        self.len
    }
}
