//! The rosbag file's layout, scanned record by record so a damaged bag is read as far as it is
//! whole ([`scan`], [`OpenChunk`]), and the repaired copy given to the `rosbag` crate when its
//! header does not agree with its size.

use std::path::{Path, PathBuf};

use super::BagDamage;

const VERSION_LINE: &[u8] = b"#ROSBAG V2.0\n";
const OP_BAG_HEADER: u8 = 0x03;
const OP_CHUNK: u8 = 0x05;
const OP_INDEX_DATA: u8 = 0x04;
const OP_MSG_DATA: u8 = 0x02;
const OP_CONNECTION: u8 = 0x07;

/// The chunk a killed recorder left open: rosbag writes a chunk's header with `size` 0 and data
/// length 0 and fills them in when it closes the chunk, so the records written since (connections
/// and messages, uncompressed) follow a chunk record that looks empty.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenChunk {
    /// Where the chunk header's `size` value (4 bytes) and the chunk's data length are.
    pub size_at: usize,
    pub data_len_at: usize,
    /// The whole records after the header: `[data_start, data_end)`, `records` of them.
    pub data_start: usize,
    pub data_end: usize,
    pub records: usize,
}

/// The layout of a bag file as far as it is whole.
#[derive(Debug, Clone, PartialEq)]
pub struct BagLayout {
    /// End of the bag header record: the first chunk starts here.
    pub chunks_start: usize,
    /// The header's `index_pos` and where its 8 bytes are in the file.
    pub index_pos: u64,
    pub index_pos_at: usize,
    /// End of the last whole chunk-section record (chunk or index data) from `chunks_start`.
    pub whole_end: usize,
    /// Whole chunks in `[chunks_start, whole_end)` (an open chunk included).
    pub chunks: usize,
    /// The last chunk, left open by a killed recorder, if any (its records end at `whole_end`).
    pub open_chunk: Option<OpenChunk>,
}

impl BagLayout {
    /// The header agrees with the file: the chunk section ends at `index_pos` and nothing in
    /// it is cut.
    pub fn is_whole(&self, file_bytes: usize) -> bool {
        self.index_pos as usize >= self.chunks_start
            && self.index_pos as usize <= file_bytes
            && self.whole_end == self.index_pos as usize
    }
}

/// A record header's fields: (name, value, offset of the value in the file).
type HeaderFields<'a> = Vec<(&'a [u8], &'a [u8], usize)>;

/// One record's header fields and its end (None: the record is cut or malformed).
fn record_at(data: &[u8], pos: usize) -> Option<(HeaderFields<'_>, usize)> {
    let u32_at = |p: usize| data.get(p..p + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    let header_len = u32_at(pos)?;
    let header_start = pos + 4;
    let header = data.get(header_start..header_start.checked_add(header_len)?)?;
    let mut fields = Vec::new();
    let mut i = 0;
    while i < header.len() {
        let len = u32::from_le_bytes(header.get(i..i + 4)?.try_into().ok()?) as usize;
        let field = header.get(i + 4..(i + 4).checked_add(len)?)?;
        let eq = field.iter().position(|&b| b == b'=')?;
        fields.push((&field[..eq], &field[eq + 1..], header_start + i + 4 + eq + 1));
        i += 4 + len;
    }
    let data_len_at = header_start + header_len;
    let data_len = u32_at(data_len_at)?;
    let end = (data_len_at + 4).checked_add(data_len)?;
    (end <= data.len()).then_some((fields, end))
}

fn op_of(fields: &[(&[u8], &[u8], usize)]) -> Option<u8> {
    fields.iter().find(|(k, _, _)| *k == b"op").and_then(|(_, v, _)| v.first().copied())
}

/// Scans a bag's bytes: the header and the whole records of the chunk section. An error when
/// it is not a rosbag 2.0 file or its header record is cut.
pub fn scan(data: &[u8]) -> Result<BagLayout, String> {
    if !data.starts_with(VERSION_LINE) {
        return Err("not a rosbag 2.0 file (no `#ROSBAG V2.0` line)".into());
    }
    let (fields, chunks_start) =
        record_at(data, VERSION_LINE.len()).ok_or("the bag header record is cut: nothing to read")?;
    if op_of(&fields) != Some(OP_BAG_HEADER) {
        return Err("the first record is not a bag header".into());
    }
    let (index_pos, index_pos_at) = fields
        .iter()
        .find(|(k, v, _)| *k == b"index_pos" && v.len() == 8)
        .map(|(_, v, at)| (u64::from_le_bytes((*v).try_into().expect("8 bytes")), *at))
        .ok_or("the bag header has no index_pos")?;
    let mut pos = chunks_start;
    let mut chunks = 0;
    let mut open_chunk = None;
    // Up to index_pos when the header is right, else as far as records are whole.
    let limit = if index_pos as usize >= chunks_start && index_pos as usize <= data.len() {
        index_pos as usize
    } else {
        data.len()
    };
    while pos < limit {
        let Some((fields, end)) = record_at(data, pos) else { break };
        match op_of(&fields) {
            Some(OP_CHUNK) if open_chunk_at(data, pos, &fields, end).is_some() => {
                let open = open_chunk_at(data, pos, &fields, end).expect("checked");
                pos = open.data_end;
                chunks += 1;
                open_chunk = Some(open);
                break;
            }
            Some(OP_CHUNK) => chunks += 1,
            Some(OP_INDEX_DATA) => {}
            _ => break, // the index section (connections, chunk infos) of a bag whose header is off
        }
        if end > limit {
            break;
        }
        pos = end;
    }
    Ok(BagLayout { chunks_start, index_pos, index_pos_at, whole_end: pos, chunks, open_chunk })
}

/// The chunk record at `pos` (header `fields`, ending at `end`) as an open chunk: an
/// uncompressed chunk with data length 0 followed by whole connection and message records.
fn open_chunk_at(data: &[u8], pos: usize, fields: &[(&[u8], &[u8], usize)], end: usize) -> Option<OpenChunk> {
    let header_len = u32::from_le_bytes(data.get(pos..pos + 4)?.try_into().ok()?) as usize;
    let data_len_at = pos + 4 + header_len;
    if end != data_len_at + 4 {
        return None; // not empty: a closed chunk
    }
    let value = |k: &[u8]| fields.iter().find(|(key, _, _)| *key == k).map(|(_, v, at)| (*v, *at));
    if value(b"compression").map(|(v, _)| v) != Some(b"none".as_slice()) {
        return None;
    }
    let (size, size_at) = value(b"size")?;
    if size.len() != 4 || size != [0u8; 4] {
        return None;
    }
    let mut p = end;
    let mut records = 0;
    while let Some((f, e)) = record_at(data, p) {
        if !matches!(op_of(&f), Some(OP_MSG_DATA | OP_CONNECTION)) {
            break;
        }
        p = e;
        records += 1;
    }
    (records > 0).then_some(OpenChunk { size_at, data_len_at, data_start: end, data_end: p, records })
}

/// A repaired copy of a damaged bag in the temp folder, removed when dropped.
pub(super) struct RepairedCopy(PathBuf);

impl Drop for RepairedCopy {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The file `rosbag` may open for `path` (the file itself, or a repaired copy: the whole chunks
/// with the header's index_pos at their end) and the damage, if any.
pub(super) fn openable(path: &Path) -> Result<(PathBuf, Option<RepairedCopy>, Option<BagDamage>), String> {
    let data = std::fs::read(path).map_err(|e| format!("cannot open: {e}"))?;
    let layout = scan(&data).map_err(|e| format!("cannot open: {e}"))?;
    if layout.is_whole(data.len()) {
        return Ok((path.to_path_buf(), None, None));
    }
    let reason = if let (0, Some(open)) = (layout.index_pos, &layout.open_chunk) {
        format!(
            "index_pos 0 in the header: a recording that was never closed (`.bag.active`); its open last chunk read ({} records)",
            open.records
        )
    } else if layout.index_pos == 0 {
        "index_pos 0 in the header: a recording that was never closed (`.bag.active`)".to_string()
    } else if layout.index_pos as usize > data.len() {
        format!("truncated: the header puts the index at byte {}, the file has {}", layout.index_pos, data.len())
    } else {
        format!("the chunk section is cut at byte {} of {}", layout.whole_end, layout.index_pos)
    };
    let damage = BagDamage {
        file_bytes: data.len() as u64,
        read_bytes: layout.whole_end as u64,
        chunks_read: layout.chunks,
        bad_records: 0,
        reason,
    };
    if layout.chunks == 0 {
        return Err(format!("{damage}: no whole chunk, no message to read"));
    }
    static COPIES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let copy = std::env::temp_dir().join(format!(
        "motomini_dik_repaired_{}_{}.bag",
        std::process::id(),
        COPIES.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    ));
    let mut repaired = data[..layout.whole_end].to_vec();
    repaired[layout.index_pos_at..layout.index_pos_at + 8].copy_from_slice(&(layout.whole_end as u64).to_le_bytes());
    // The open chunk closed as rosbag would have: its size and data length over its records.
    if let Some(open) = &layout.open_chunk {
        let len = ((open.data_end - open.data_start) as u32).to_le_bytes();
        repaired[open.size_at..open.size_at + 4].copy_from_slice(&len);
        repaired[open.data_len_at..open.data_len_at + 4].copy_from_slice(&len);
    }
    std::fs::write(&copy, &repaired)
        .map_err(|e| format!("{damage}; cannot write a repaired copy {}: {e}", copy.display()))?;
    Ok((copy.clone(), Some(RepairedCopy(copy)), Some(damage)))
}
