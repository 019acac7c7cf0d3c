//! Reading MCAP logs that may be hostile. [`McapLog::open`] walks the file's records itself
//! before the `mcap` crate parses anything: MCAP's framing is the 8 magic bytes, then records
//! of an opcode (`u8`), a length (`u64`) and a body, then the footer and the magic again
//! (<https://mcap.dev/spec>). Every record's claimed length is checked against the bytes left,
//! every length-prefixed field inside a record against the record's own length, each chunk's
//! claimed uncompressed size against [`MAX_CHUNK_BYTES`] and [`MAX_COMPRESSION_RATIO`] times
//! its compressed size (and all chunks' against [`MAX_UNCOMPRESSED_BYTES`]), and the CRCs the
//! file carries (each chunk's `uncompressed_crc`, the data section's in its data end record,
//! the summary's in the footer, an attachment's) are compared. A file that passes holds no
//! size the `mcap` crate could trust into a huge allocation (before this check, one flipped
//! bit in a chunk header made it reserve 9.8·10¹⁵ bytes and abort); one that fails is a
//! [`McapError`] naming the corrupt record by its byte offset and opcode.
//!
//! The cpgwalk logs this reads: the rollout logs of `cpgwalk simulate --mcap` and `evolve`
//! (complete files, [`Ending::Complete`]) and the bench logs of `cpgwalk run --log` and
//! bench evolution, which a crash or a power cut may end mid-record
//! ([`Ending::MayBeCut`]: the log is read up to its last whole record).

use std::collections::BTreeMap;
use std::io::Read;

/// The magic bytes at the start and the end of every MCAP file.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// The most bytes one chunk may hold uncompressed (64 MiB). cpgwalk writes chunks of 256 KiB
/// (rollout logs) and 64 KiB (bench logs); other writers' defaults are of that order too.
pub const MAX_CHUNK_BYTES: u64 = 64 << 20;

/// The most a chunk may claim to expand when decompressed: its uncompressed size is at most
/// this many times its compressed size. LZ4 cannot expand more than 255 times; zstd
/// compresses the JSON messages of cpgwalk's logs about 10 times.
pub const MAX_COMPRESSION_RATIO: u64 = 1024;

/// The most bytes all of a file's chunks may hold uncompressed together (8 GiB: a rollout log
/// of `gait::limits::MAX_STEPS` samples is about 2 GB of JSON messages).
pub const MAX_UNCOMPRESSED_BYTES: u64 = 8 << 30;

/// The opcodes of the records of MCAP version 0.
mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const ATTACHMENT: u8 = 0x09;
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// The name of a record kind, for messages.
pub fn opcode_name(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => "unknown",
    }
}

/// Bytes of a record's framing: the opcode and the length.
const RECORD_HEADER: usize = 9;

/// How a log may end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// With the footer and the magic bytes (a rollout log, written in one go).
    Complete,
    /// Anywhere, possibly mid-record: a bench log whose run crashed is read up to its last
    /// whole record ([`McapLog::cut_at`]). A footer, if there is one, is still checked.
    MayBeCut,
}

/// Why a file is not a readable MCAP log.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum McapError {
    /// The file does not start with [`MAGIC`].
    #[error("not an MCAP file: it does not start with the MCAP magic bytes")]
    NotMcap,
    /// A record of the file is corrupt.
    #[error(
        "corrupt {} record (opcode {opcode:#04x}) at byte {offset}: {problem}",
        opcode_name(*.opcode)
    )]
    Corrupt {
        /// Where the record starts in the file.
        offset: u64,
        /// Its opcode.
        opcode: u8,
        /// What is wrong with it.
        problem: String,
    },
    /// A record inside a chunk is corrupt.
    #[error(
        "corrupt {} record (opcode {opcode:#04x}) at byte {inner} of the records of the chunk \
         at byte {chunk}: {problem}",
        opcode_name(*.opcode)
    )]
    CorruptInChunk {
        /// Where the chunk starts in the file.
        chunk: u64,
        /// Where the record starts in the chunk's uncompressed records.
        inner: u64,
        /// Its opcode.
        opcode: u8,
        /// What is wrong with it.
        problem: String,
    },
    /// A complete log was expected, and the file ends before its footer and magic bytes.
    #[error(
        "the file ends at byte {len} before the MCAP footer and end magic: it was cut short \
         (or a record's length is corrupt)"
    )]
    Truncated {
        /// The file's length.
        len: u64,
    },
    /// The `mcap` crate refused a record the checks passed.
    #[error("unreadable MCAP record: {0}")]
    Read(String),
}

/// A message of the log: its channel's topic, its times and its bytes.
pub type Message<'a> = mcap::Message<'a>;

/// An MCAP log whose records are all checked ([`McapLog::open`]).
#[derive(Debug)]
pub struct McapLog<'a> {
    /// The whole records: the file, or its part up to the cut.
    records: &'a [u8],
    cut: Option<u64>,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    messages: u64,
}

impl<'a> McapLog<'a> {
    /// Checks every record of `bytes` (see the crate's documentation).
    ///
    /// # Errors
    /// The first corrupt record, by its offset and opcode; or [`McapError::NotMcap`], or
    /// [`McapError::Truncated`] for a [`Ending::Complete`] log cut short.
    pub fn open(bytes: &'a [u8], ending: Ending) -> Result<Self, McapError> {
        Walk::new(bytes, ending)?.run()
    }

    /// Where a log cut short ([`Ending::MayBeCut`]) ends: the offset of its last whole
    /// record's end, `None` for a file that ends with its footer and magic bytes.
    pub fn cut_at(&self) -> Option<u64> {
        self.cut
    }

    /// The last metadata record named `name`.
    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }

    /// How many message records the data section holds, in chunks or not (those after the
    /// data end record are no part of it, and [`McapLog::messages`] does not read them).
    pub fn message_count(&self) -> u64 {
        self.messages
    }

    /// The messages in file order, parsed by the `mcap` crate from the checked records; the
    /// iteration ends after the first error.
    pub fn messages(&self) -> Messages<'a> {
        let options = mcap::read::Options::IgnoreEndMagic.into();
        match mcap::MessageStream::new_with_options(self.records, options) {
            Ok(stream) => Messages {
                stream: Some(stream),
                failed: None,
            },
            Err(e) => Messages {
                stream: None,
                failed: Some(McapError::Read(e.to_string())),
            },
        }
    }
}

/// The messages of an [`McapLog`] ([`McapLog::messages`]).
pub struct Messages<'a> {
    stream: Option<mcap::MessageStream<'a>>,
    failed: Option<McapError>,
}

impl<'a> Iterator for Messages<'a> {
    type Item = Result<Message<'a>, McapError>;

    fn next(&mut self) -> Option<Self::Item> {
        if let Some(e) = self.failed.take() {
            return Some(Err(e));
        }
        match self.stream.as_mut()?.next()? {
            Ok(m) => Some(Ok(m)),
            Err(e) => {
                self.stream = None;
                Some(Err(McapError::Read(e.to_string())))
            }
        }
    }
}

/// The walk over a file's records.
struct Walk<'a> {
    bytes: &'a [u8],
    ending: Ending,
    uncompressed: u64,
    messages: u64,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Where the records after the data end record start (the summary section's candidates).
    after_data_end: Vec<u64>,
    data_end: bool,
}

impl<'a> Walk<'a> {
    fn new(bytes: &'a [u8], ending: Ending) -> Result<Self, McapError> {
        if !bytes.starts_with(MAGIC) {
            return Err(McapError::NotMcap);
        }
        Ok(Self {
            bytes,
            ending,
            uncompressed: 0,
            messages: 0,
            metadata: Vec::new(),
            after_data_end: Vec::new(),
            data_end: false,
        })
    }

    fn run(mut self) -> Result<McapLog<'a>, McapError> {
        let len = self.bytes.len();
        let mut pos = MAGIC.len();
        loop {
            let left = len - pos;
            let whole = left >= RECORD_HEADER && {
                let claimed = u64_at(self.bytes, pos + 1);
                claimed <= (left - RECORD_HEADER) as u64
            };
            if !whole {
                if self.ending == Ending::MayBeCut {
                    return Ok(self.finish(pos, Some(pos as u64)));
                }
                if left >= RECORD_HEADER {
                    return Err(McapError::Corrupt {
                        offset: pos as u64,
                        opcode: self.bytes[pos],
                        problem: format!(
                            "it claims {} bytes, and the file has {} left",
                            u64_at(self.bytes, pos + 1),
                            left - RECORD_HEADER
                        ),
                    });
                }
                return Err(McapError::Truncated { len: len as u64 });
            }
            let opcode = self.bytes[pos];
            let body_len = u64_at(self.bytes, pos + 1) as usize;
            let body = &self.bytes[pos + RECORD_HEADER..pos + RECORD_HEADER + body_len];
            let corrupt = |problem: String| McapError::Corrupt {
                offset: pos as u64,
                opcode,
                problem,
            };
            if self.data_end {
                self.after_data_end.push(pos as u64);
            }
            match opcode {
                op::CHUNK => self.chunk(pos, body)?,
                op::DATA_END => {
                    let saved = Fields::new(body).u32("data_section_crc").map_err(corrupt)?;
                    let computed = crc32fast::hash(&self.bytes[..pos]);
                    if saved != 0 && saved != computed {
                        return Err(corrupt(format!(
                            "the data section's CRC is {computed:#010x}, the file says \
                             {saved:#010x}: some byte before it is corrupt"
                        )));
                    }
                    self.data_end = true;
                }
                op::FOOTER => {
                    self.footer(pos, body).map_err(corrupt)?;
                    let end = pos + RECORD_HEADER + body_len;
                    let after = &self.bytes[end..];
                    if self.ending == Ending::MayBeCut
                        && after.len() < MAGIC.len()
                        && MAGIC.starts_with(after)
                    {
                        // Cut in the end magic: everything before it is whole.
                        return Ok(self.finish(pos, Some(end as u64)));
                    }
                    if after != MAGIC {
                        return Err(corrupt(format!(
                            "the footer must be followed by the 8 magic bytes and nothing \
                             else; {} bytes follow",
                            len - end
                        )));
                    }
                    return Ok(self.finish(pos, None));
                }
                _ => {
                    if opcode == op::MESSAGE && !self.data_end {
                        self.messages += 1;
                    }
                    if let Some(m) = check_record(opcode, body, len as u64).map_err(corrupt)? {
                        self.metadata.push(m);
                    }
                }
            }
            pos += RECORD_HEADER + body_len;
        }
    }

    /// The log once its records up to `end` are checked.
    fn finish(self, end: usize, cut: Option<u64>) -> McapLog<'a> {
        McapLog {
            records: &self.bytes[..end],
            cut,
            metadata: self.metadata,
            messages: self.messages,
        }
    }

    /// Checks the footer at `pos`: its offsets name records of the summary and its CRC
    /// matches.
    fn footer(&self, pos: usize, body: &[u8]) -> Result<(), String> {
        let mut f = Fields::new(body);
        let summary_start = f.u64("summary_start")?;
        let summary_offset_start = f.u64("summary_offset_start")?;
        let saved = f.u32("summary_crc")?;
        for (name, offset) in [
            ("summary_start", summary_start),
            ("summary_offset_start", summary_offset_start),
        ] {
            if offset != 0 && !self.after_data_end.contains(&offset) {
                return Err(format!(
                    "{name} = {offset} is not the start of a record after the data end record"
                ));
            }
        }
        if saved != 0 {
            let from = if summary_start == 0 {
                pos
            } else {
                summary_start as usize
            };
            let computed = crc32fast::hash(&self.bytes[from..pos + RECORD_HEADER + 16]);
            if computed != saved {
                return Err(format!(
                    "the summary's CRC is {computed:#010x}, the footer says {saved:#010x}: some \
                     byte of the summary is corrupt"
                ));
            }
        }
        Ok(())
    }

    /// Checks the chunk at `pos`: its header, its claimed uncompressed size, its
    /// decompressed records and their CRC.
    fn chunk(&mut self, pos: usize, body: &[u8]) -> Result<(), McapError> {
        let corrupt = |problem: String| McapError::Corrupt {
            offset: pos as u64,
            opcode: op::CHUNK,
            problem,
        };
        let mut f = Fields::new(body);
        let header = (|| {
            f.u64("message_start_time")?;
            f.u64("message_end_time")?;
            let size = f.u64("uncompressed_size")?;
            let crc = f.u32("uncompressed_crc")?;
            let compression = f.string("compression")?;
            let records = f.bytes64("records")?;
            Ok::<_, String>((size, crc, compression, records))
        })();
        let (size, crc, compression, records) = header.map_err(corrupt)?;
        let compressed = records.len() as u64;
        if compression.is_empty() && size != compressed {
            return Err(corrupt(format!(
                "uncompressed, it claims {size} bytes of records and holds {compressed}"
            )));
        }
        let most = MAX_CHUNK_BYTES.min(compressed.saturating_mul(MAX_COMPRESSION_RATIO));
        if size > most {
            return Err(corrupt(format!(
                "it claims {size} bytes uncompressed from {compressed} compressed: more than \
                 {MAX_CHUNK_BYTES} bytes or {MAX_COMPRESSION_RATIO} times its compressed size"
            )));
        }
        self.uncompressed += size;
        if self.uncompressed > MAX_UNCOMPRESSED_BYTES {
            return Err(corrupt(format!(
                "the chunks up to this one claim {} bytes uncompressed, more than the \
                 {MAX_UNCOMPRESSED_BYTES} any log may hold",
                self.uncompressed
            )));
        }
        let owned;
        let plain: &[u8] = match compression {
            "" => records,
            "zstd" => {
                owned = zstd::bulk::decompress(records, size as usize)
                    .map_err(|e| corrupt(format!("its zstd records do not decompress: {e}")))?;
                &owned
            }
            "lz4" => {
                let mut out = Vec::new();
                lz4::Decoder::new(records)
                    .and_then(|d| d.take(size + 1).read_to_end(&mut out))
                    .map_err(|e| corrupt(format!("its lz4 records do not decompress: {e}")))?;
                owned = out;
                &owned
            }
            other => {
                return Err(corrupt(format!(
                    "unsupported compression {other:?} (this reader knows zstd, lz4 and none)"
                )));
            }
        };
        if plain.len() as u64 != size {
            return Err(corrupt(format!(
                "it claims {size} bytes uncompressed and decompresses to {}",
                plain.len()
            )));
        }
        if crc != 0 && crc32fast::hash(plain) != crc {
            return Err(corrupt(format!(
                "its records' CRC is {:#010x}, the chunk says {crc:#010x}: a byte of the chunk \
                 is corrupt",
                crc32fast::hash(plain)
            )));
        }
        let mut inner = 0;
        while inner < plain.len() {
            let left = plain.len() - inner;
            let opcode = plain.get(inner).copied().unwrap_or(0);
            let in_chunk = |problem: String| McapError::CorruptInChunk {
                chunk: pos as u64,
                inner: inner as u64,
                opcode,
                problem,
            };
            if left < RECORD_HEADER {
                return Err(in_chunk(format!(
                    "{left} bytes are left in the chunk, fewer than a record's opcode and length"
                )));
            }
            let claimed = u64_at(plain, inner + 1);
            if claimed > (left - RECORD_HEADER) as u64 {
                return Err(in_chunk(format!(
                    "it claims {claimed} bytes, and the chunk has {} left",
                    left - RECORD_HEADER
                )));
            }
            let body = &plain[inner + RECORD_HEADER..inner + RECORD_HEADER + claimed as usize];
            if !matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
                return Err(in_chunk(
                    "a chunk holds only schema, channel and message records".into(),
                ));
            }
            if opcode == op::MESSAGE && !self.data_end {
                self.messages += 1;
            }
            check_record(opcode, body, self.bytes.len() as u64).map_err(in_chunk)?;
            inner += RECORD_HEADER + claimed as usize;
        }
        Ok(())
    }
}

/// The little-endian `u64` at `at` (the caller checked the 8 bytes are there).
fn u64_at(bytes: &[u8], at: usize) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&bytes[at..at + 8]);
    u64::from_le_bytes(b)
}

/// A record of a kind other than chunk, data end and footer: every field that has a length
/// fits in the record, and the offsets of index records are inside the file of `file_len`
/// bytes. A metadata record's name and map are returned.
#[expect(
    clippy::type_complexity,
    reason = "the metadata record, named as the mcap crate names it"
)]
fn check_record(
    opcode: u8,
    body: &[u8],
    file_len: u64,
) -> Result<Option<(String, BTreeMap<String, String>)>, String> {
    let mut f = Fields::new(body);
    let inside = |name: &str, offset: u64, length: u64| {
        if offset.checked_add(length).is_none_or(|end| end > file_len) {
            return Err(format!(
                "{name} = {offset} and its length {length} point past the file's {file_len} bytes"
            ));
        }
        Ok(())
    };
    match opcode {
        op::HEADER => {
            f.string("profile")?;
            f.string("library")?;
        }
        op::SCHEMA => {
            f.u16("id")?;
            f.string("name")?;
            f.string("encoding")?;
            f.bytes32("data")?;
        }
        op::CHANNEL => {
            f.u16("id")?;
            f.u16("schema_id")?;
            f.string("topic")?;
            f.string("message_encoding")?;
            f.string_map("metadata")?;
        }
        op::MESSAGE => {
            f.u16("channel_id")?;
            f.u32("sequence")?;
            f.u64("log_time")?;
            f.u64("publish_time")?;
        }
        op::MESSAGE_INDEX => {
            f.u16("channel_id")?;
            f.fixed_map("records", 16)?;
        }
        op::CHUNK_INDEX => {
            f.u64("message_start_time")?;
            f.u64("message_end_time")?;
            let offset = f.u64("chunk_start_offset")?;
            let length = f.u64("chunk_length")?;
            inside("chunk_start_offset", offset, length)?;
            f.fixed_map("message_index_offsets", 10)?;
            f.u64("message_index_length")?;
            f.string("compression")?;
            f.u64("compressed_size")?;
            f.u64("uncompressed_size")?;
        }
        op::ATTACHMENT => {
            f.u64("log_time")?;
            f.u64("create_time")?;
            f.string("name")?;
            f.string("media_type")?;
            f.bytes64("data")?;
            let covered = body.len() - f.rest.len();
            let saved = f.u32("crc")?;
            let computed = crc32fast::hash(&body[..covered]);
            if saved != 0 && saved != computed {
                return Err(format!(
                    "its CRC is {computed:#010x}, the record says {saved:#010x}"
                ));
            }
        }
        op::ATTACHMENT_INDEX => {
            let offset = f.u64("offset")?;
            let length = f.u64("length")?;
            inside("offset", offset, length)?;
            f.u64("log_time")?;
            f.u64("create_time")?;
            f.u64("data_size")?;
            f.string("name")?;
            f.string("media_type")?;
        }
        op::STATISTICS => {
            f.u64("message_count")?;
            f.u16("schema_count")?;
            f.u32("channel_count")?;
            f.u32("attachment_count")?;
            f.u32("metadata_count")?;
            f.u32("chunk_count")?;
            f.u64("message_start_time")?;
            f.u64("message_end_time")?;
            f.fixed_map("channel_message_counts", 10)?;
        }
        op::METADATA => {
            let name = f.string("name")?.to_string();
            let map = f.string_map("metadata")?;
            return Ok(Some((name, map)));
        }
        op::METADATA_INDEX => {
            let offset = f.u64("offset")?;
            let length = f.u64("length")?;
            inside("offset", offset, length)?;
            f.string("name")?;
        }
        op::SUMMARY_OFFSET => {
            f.fixed("group_opcode", 1)?;
            let start = f.u64("group_start")?;
            let length = f.u64("group_length")?;
            inside("group_start", start, length)?;
        }
        // Unknown opcodes are skipped, as the specification asks (the framing was checked).
        _ => {}
    }
    Ok(None)
}

/// The fields of a record's body, read in order; each takes only bytes that are there.
struct Fields<'a> {
    rest: &'a [u8],
}

impl<'a> Fields<'a> {
    fn new(body: &'a [u8]) -> Self {
        Self { rest: body }
    }

    fn fixed(&mut self, name: &str, n: u64) -> Result<&'a [u8], String> {
        if n > self.rest.len() as u64 {
            return Err(format!(
                "field {name} needs {n} bytes, and the record has {} left",
                self.rest.len()
            ));
        }
        let (field, rest) = self.rest.split_at(n as usize);
        self.rest = rest;
        Ok(field)
    }

    fn u16(&mut self, name: &str) -> Result<u16, String> {
        let b = self.fixed(name, 2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    fn u32(&mut self, name: &str) -> Result<u32, String> {
        let b = self.fixed(name, 4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self, name: &str) -> Result<u64, String> {
        Ok(u64_at(self.fixed(name, 8)?, 0))
    }

    fn bytes32(&mut self, name: &str) -> Result<&'a [u8], String> {
        let n = self.u32(name)?;
        self.fixed(name, u64::from(n))
    }

    fn bytes64(&mut self, name: &str) -> Result<&'a [u8], String> {
        let n = self.u64(name)?;
        self.fixed(name, n)
    }

    fn string(&mut self, name: &str) -> Result<&'a str, String> {
        let bytes = self.bytes32(name)?;
        std::str::from_utf8(bytes).map_err(|e| format!("field {name} is not UTF-8: {e}"))
    }

    /// A map of strings: its byte length, then key and value strings filling it exactly.
    fn string_map(&mut self, name: &str) -> Result<BTreeMap<String, String>, String> {
        let mut entries = Fields::new(self.bytes32(name)?);
        let mut map = BTreeMap::new();
        while !entries.rest.is_empty() {
            let key = entries.string(name)?;
            let value = entries.string(name)?;
            if map.insert(key.to_string(), value.to_string()).is_some() {
                return Err(format!("field {name} has the key {key:?} twice"));
            }
        }
        Ok(map)
    }

    /// A map or array of fixed-size entries: its byte length, a multiple of `entry`.
    fn fixed_map(&mut self, name: &str, entry: usize) -> Result<(), String> {
        let bytes = self.bytes32(name)?;
        if bytes.len() % entry != 0 {
            return Err(format!(
                "field {name} has {} bytes, not a whole number of {entry}-byte entries",
                bytes.len()
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
