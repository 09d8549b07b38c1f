//! Damaged bags (issue 12): `bench_report` and `results::bag` read what they can of a truncated
//! bag or of the `.bag.active` a killed recorder leaves (the whole chunks), say how much they
//! skipped, and never panic.
//!
//! The fixture test/data/synthetic_run.bag has one chunk; the multi-chunk bags here are the same
//! records re-chunked (8 uncompressed chunks, the connections in the first), written by a small
//! rosbag 2.0 writer below, then cut.

use std::path::{Path, PathBuf};
use std::process::Command;

use motomini_dik::kinematics::Chain;
use motomini_dik_ros::bag::{read_run, scan};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("refuse_bags_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn u32_at(d: &[u8], p: usize) -> usize {
    u32::from_le_bytes(d[p..p + 4].try_into().unwrap()) as usize
}

/// (header bytes, data bytes, end) of the record at `pos`.
fn record(d: &[u8], pos: usize) -> (&[u8], &[u8], usize) {
    let hl = u32_at(d, pos);
    let header = &d[pos + 4..pos + 4 + hl];
    let dl = u32_at(d, pos + 4 + hl);
    let data = &d[pos + 8 + hl..pos + 8 + hl + dl];
    (header, data, pos + 8 + hl + dl)
}

fn op(header: &[u8]) -> u8 {
    let mut i = 0;
    while i < header.len() {
        let l = u32_at(header, i);
        let f = &header[i + 4..i + 4 + l];
        if f.starts_with(b"op=") {
            return f[3];
        }
        i += 4 + l;
    }
    panic!("no op");
}

fn field(name: &str, value: &[u8]) -> Vec<u8> {
    let mut f = Vec::new();
    f.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
    f.extend_from_slice(name.as_bytes());
    f.push(b'=');
    f.extend_from_slice(value);
    f
}

fn write_record(out: &mut Vec<u8>, header: &[u8], data: &[u8]) {
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

/// The fixture's records re-chunked into `n` chunks: (bytes, offset of the header's index_pos value).
fn rechunked(n: usize) -> Vec<u8> {
    let d = std::fs::read(root().join("test/data/synthetic_run.bag")).unwrap();
    let (_, _, mut pos) = record(&d, 13);
    let mut connections = Vec::new();
    let mut messages = Vec::new();
    // The chunk section: chunks (op 5), each holding connection (7) and message (2) records.
    loop {
        let (h, data, end) = record(&d, pos);
        match op(h) {
            0x05 => {
                let mut p = 0;
                while p < data.len() {
                    let (ih, _, iend) = record(data, p);
                    if op(ih) == 0x07 {
                        connections.push(data[p..iend].to_vec())
                    } else {
                        messages.push(data[p..iend].to_vec())
                    }
                    p = iend;
                }
            }
            0x04 => {}
            _ => break,
        }
        pos = end;
    }
    let mut chunks: Vec<Vec<u8>> = vec![connections.concat()];
    let per = messages.len().div_ceil(n);
    for (k, group) in messages.chunks(per).enumerate() {
        if k == 0 {
            chunks[0].extend(group.concat());
        } else {
            chunks.push(group.concat());
        }
    }
    let mut body = Vec::new();
    for c in &chunks {
        let header =
            [field("op", &[0x05]), field("compression", b"none"), field("size", &(c.len() as u32).to_le_bytes())]
                .concat();
        write_record(&mut body, &header, c);
    }
    let mut out = b"#ROSBAG V2.0\n".to_vec();
    let header_len_guess = {
        let h = [
            field("op", &[0x03]),
            field("index_pos", &0u64.to_le_bytes()),
            field("conn_count", &(connections.len() as u32).to_le_bytes()),
            field("chunk_count", &(chunks.len() as u32).to_le_bytes()),
        ]
        .concat();
        h.len()
    };
    let index_pos = (out.len() + 4 + header_len_guess + 4 + 16 + body.len()) as u64;
    let header = [
        field("op", &[0x03]),
        field("index_pos", &index_pos.to_le_bytes()),
        field("conn_count", &(connections.len() as u32).to_le_bytes()),
        field("chunk_count", &(chunks.len() as u32).to_le_bytes()),
    ]
    .concat();
    write_record(&mut out, &header, &[b' '; 16]);
    out.extend(body);
    assert_eq!(out.len() as u64, index_pos);
    out
}

fn bench_report(bag: &Path, out: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bench_report-bin"))
        .args(["--out", tmp(out).to_str().unwrap(), "--run", "fast", bag.to_str().unwrap(), "h"])
        .output()
        .unwrap()
}

#[test]
fn a_rechunked_whole_bag_reads_as_the_fixture() {
    let chain = Chain::motomini().unwrap();
    let bytes = rechunked(8);
    assert!(scan(&bytes).unwrap().is_whole(bytes.len()));
    let path = tmp("whole.bag");
    std::fs::write(&path, &bytes).unwrap();
    let run = read_run(&path, &chain).unwrap();
    assert_eq!(run.actual.len(), 120);
    assert!(run.damage.is_none());
}

#[test]
fn a_truncated_bag_is_read_as_far_as_its_chunks_are_whole() {
    let chain = Chain::motomini().unwrap();
    let bytes = rechunked(8);
    let path = tmp("half.bag");
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let run = read_run(&path, &chain).unwrap();
    let damage = run.damage.clone().expect("damage reported");
    println!("{}: {damage}", path.display());
    assert!(run.actual.len() >= 2 && run.actual.len() < 120, "{} joint states", run.actual.len());
    assert!(damage.skipped_bytes() > 0 && damage.chunks_read >= 2, "{damage}");
    assert!(damage.to_string().starts_with("damaged bag (truncated"), "{damage}");
    // bench_report: a report from what was read, the damage on stderr, no panic.
    let o = bench_report(&path, "half_out");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("WARNING") && stderr.contains("half.bag: damaged bag") && stderr.contains("skipped"),
        "{stderr}"
    );
}

#[test]
fn an_active_bag_of_a_killed_recorder_is_read_as_far_as_its_chunks_are_whole() {
    let chain = Chain::motomini().unwrap();
    let mut bytes = rechunked(8);
    // What rosbag record leaves: index_pos 0 in the header, the last chunk cut.
    let layout = scan(&bytes).unwrap();
    bytes[layout.index_pos_at..layout.index_pos_at + 8].copy_from_slice(&0u64.to_le_bytes());
    bytes.truncate(bytes.len() - 700);
    let path = tmp("run.bag.active");
    std::fs::write(&path, &bytes).unwrap();
    let run = read_run(&path, &chain).unwrap();
    let damage = run.damage.expect("damage");
    assert!(damage.reason.contains(".bag.active"), "{damage}");
    assert_eq!(damage.chunks_read, 7, "{damage}");
    assert!(run.actual.len() > 60, "{}", run.actual.len());
    let o = bench_report(&path, "active_out");
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
}

fn read_run_of(bytes: &[u8], name: &str, chain: &Chain) -> usize {
    let path = tmp(name);
    std::fs::write(&path, bytes).unwrap();
    read_run(&path, chain).map(|r| r.actual.len()).unwrap_or(0)
}

#[test]
fn the_open_chunk_of_a_killed_recorder_is_read_too() {
    let chain = Chain::motomini().unwrap();
    let mut bytes = rechunked(8);
    let layout = scan(&bytes).unwrap();
    // The last chunk as rosbag record leaves it when killed: its header written with size 0
    // and data length 0 (filled in only when the chunk closes), the records after it, the last
    // one cut; index_pos 0 in the bag header.
    let mut pos = layout.chunks_start;
    let mut last = pos;
    while pos < bytes.len() {
        let (h, _, end) = record(&bytes, pos);
        if op(h) == 0x05 {
            last = pos;
        }
        pos = end;
    }
    let header_len = u32_at(&bytes, last);
    let data_len_at = last + 4 + header_len;
    let header = bytes[last + 4..data_len_at].to_vec();
    let size_at = last + 4 + header.windows(5).position(|w| w == b"size=").unwrap() + 5;
    bytes[size_at..size_at + 4].copy_from_slice(&0u32.to_le_bytes());
    bytes[data_len_at..data_len_at + 4].copy_from_slice(&0u32.to_le_bytes());
    bytes[layout.index_pos_at..layout.index_pos_at + 8].copy_from_slice(&0u64.to_le_bytes());
    bytes.truncate(bytes.len() - 30);
    let open = scan(&bytes).unwrap().open_chunk.expect("the open chunk found");
    assert_eq!(open.data_start, data_len_at + 4);
    let path = tmp("open.bag.active");
    std::fs::write(&path, &bytes).unwrap();
    let run = read_run(&path, &chain).unwrap();
    let damage = run.damage.clone().expect("damage");
    println!("{}: {damage}", path.display());
    assert!(damage.reason.contains("its open last chunk read"), "{damage}");
    assert_eq!(damage.chunks_read, 8, "{damage}");
    // Every whole record of the open chunk: the joint states of all 8 chunks (the cut record
    // at the end is the only loss), where the 7 closed chunks alone give far fewer.
    assert!(run.actual.len() >= 119, "{}", run.actual.len());
    let closed_only = read_run_of(&bytes[..data_len_at + 4], "closed_only.bag.active", &chain);
    assert!(closed_only < run.actual.len() - 5, "{closed_only} vs {}", run.actual.len());
    let o = bench_report(&path, "open_out");
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_bag_cut_inside_its_only_chunk_is_an_error_naming_the_file_not_a_panic() {
    // Issue 12's reproduction: `head -c 50%` of the one-chunk fixture.
    let bytes = std::fs::read(root().join("test/data/synthetic_run.bag")).unwrap();
    let path = tmp("h.bag");
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let chain = Chain::motomini().unwrap();
    let e = read_run(&path, &chain).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: damaged bag (truncated", path.display())) && e.contains("no whole chunk"),
        "{e}"
    );
    let o = bench_report(&path, "h_out");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("h.bag: damaged bag") && !stderr.contains("panicked"), "{stderr}");
}

#[test]
fn any_cut_of_a_bag_never_panics() {
    let chain = Chain::motomini().unwrap();
    let bytes = rechunked(8);
    let path = tmp("cut.bag");
    // Every 97th length, and garbage inside a chunk.
    for len in (0..bytes.len()).step_by(97) {
        std::fs::write(&path, &bytes[..len]).unwrap();
        match read_run(&path, &chain) {
            Ok(run) => assert!(run.damage.is_some(), "cut at {len}: damage not reported"),
            Err(e) => assert!(e.to_string().starts_with(&path.display().to_string()), "{e}"),
        }
    }
    let mut garbage = bytes.clone();
    let layout = scan(&garbage).unwrap();
    // Inside the second chunk's data: a record header length of 2^32 - 1.
    let second = layout.chunks_start + 4 + u32_at(&garbage, layout.chunks_start);
    let second = second + 4 + u32_at(&garbage, second);
    let inner = second + 4 + u32_at(&garbage, second) + 4;
    garbage[inner..inner + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    std::fs::write(&path, &garbage).unwrap();
    let run = read_run(&path, &chain).unwrap();
    let damage = run.damage.expect("damage");
    assert!(damage.bad_records >= 1, "{damage}");
}
