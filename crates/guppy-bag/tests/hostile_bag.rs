//! Hostile recordings built here byte by byte (issue 24): nested chunks, metadata and long
//! names inside compressed chunks, a million odometry messages, a decompression bomb, a corrupt
//! chunk after good data. Each is read with a counting allocator that tracks the high-water
//! mark of what this test binary holds, and a time bound with a tenfold margin for a loaded
//! two-core machine. The tests take one lock so that their peaks do not add up.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use guppy_bag::write::cdr;
use guppy_bag::{
    MAX_DECODED_BYTES, MAX_METADATA_BYTES, MAX_RECORD_BYTES, Recording, parse_recording,
};
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::nav_msgs::Odometry;
use nalgebra::{UnitQuaternion, Vector3, Vector6};

#[global_allocator]
static ALLOCATOR: guppy_alloc_count::CountingAllocator = guppy_alloc_count::CountingAllocator;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

const MIB: usize = 1 << 20;

/// Reads `bytes` and returns the recording (or the error's text), the most this binary held
/// above what it held before, and the time taken.
fn measured(bytes: &[u8]) -> (Result<Recording, String>, usize, Duration) {
    let before = guppy_alloc_count::counts().live_bytes;
    let start = Instant::now();
    let (result, counts) = guppy_alloc_count::measure(|| {
        parse_recording(bytes, "hostile.mcap").map_err(|e| e.to_string())
    });
    let elapsed = start.elapsed();
    let peak = counts.peak_bytes.saturating_sub(before);
    eprintln!("peak {} MiB, {elapsed:?}", peak / MIB);
    (result, peak, elapsed)
}

// ---- MCAP records, byte by byte (the MCAP specification's layouts, little endian) ----

fn string(out: &mut Vec<u8>, s: &[u8]) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s);
}

fn map(out: &mut Vec<u8>, entries: &[(&[u8], &[u8])]) {
    let mut body = Vec::new();
    for (k, v) in entries {
        string(&mut body, k);
        string(&mut body, v);
    }
    string(out, &body);
}

fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
    let mut out = vec![opcode];
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(body);
    out
}

fn schema(id: u16, name: &str) -> Vec<u8> {
    let mut body = id.to_le_bytes().to_vec();
    string(&mut body, name.as_bytes());
    string(&mut body, b"ros2msg");
    string(&mut body, b"");
    record(0x03, &body)
}

fn channel(id: u16, schema_id: u16, topic: &[u8]) -> Vec<u8> {
    let mut body = id.to_le_bytes().to_vec();
    body.extend_from_slice(&schema_id.to_le_bytes());
    string(&mut body, topic);
    string(&mut body, b"cdr");
    map(&mut body, &[]);
    record(0x04, &body)
}

fn message(channel_id: u16, log_time: u64, data: &[u8]) -> Vec<u8> {
    let mut body = channel_id.to_le_bytes().to_vec();
    body.extend_from_slice(&0u32.to_le_bytes());
    body.extend_from_slice(&log_time.to_le_bytes());
    body.extend_from_slice(&log_time.to_le_bytes());
    body.extend_from_slice(data);
    record(0x05, &body)
}

fn metadata(name: &str, value: &[u8]) -> Vec<u8> {
    let mut body = Vec::new();
    string(&mut body, name.as_bytes());
    map(&mut body, &[(b"k", value)]);
    record(0x0C, &body)
}

/// A chunk of `records` (already compressed when `compression` is not empty), declaring
/// `uncompressed` bytes and no CRC.
fn chunk(compression: &str, uncompressed: usize, records: &[u8]) -> Vec<u8> {
    let mut body = Vec::new();
    body.extend_from_slice(&0u64.to_le_bytes());
    body.extend_from_slice(&0u64.to_le_bytes());
    body.extend_from_slice(&(uncompressed as u64).to_le_bytes());
    body.extend_from_slice(&0u32.to_le_bytes());
    string(&mut body, compression.as_bytes());
    body.extend_from_slice(&(records.len() as u64).to_le_bytes());
    body.extend_from_slice(records);
    record(0x06, &body)
}

fn zstd_chunk(records: &[u8]) -> Vec<u8> {
    let compressed = zstd::bulk::compress(records, 1).expect("zstd");
    chunk("zstd", records.len(), &compressed)
}

/// The magic, a header, `body`, the data end, an empty footer, the magic.
fn file(body: &[u8]) -> Vec<u8> {
    let mut out = b"\x89MCAP0\r\n".to_vec();
    let mut header = Vec::new();
    string(&mut header, b"ros2");
    string(&mut header, b"hostile");
    out.extend(record(0x01, &header));
    out.extend_from_slice(body);
    out.extend(record(0x0F, &0u32.to_le_bytes()));
    out.extend(record(0x02, &[0; 20]));
    out.extend_from_slice(b"\x89MCAP0\r\n");
    out
}

fn odometry(i: u32) -> Vec<u8> {
    let t = f64::from(i) * 0.02;
    let msg = Odometry::from_state(
        Time::from_nanos(i64::from(i) * 20_000_000),
        &Vector3::new(t.sin(), t.cos(), -1.0 - 1e-3 * t),
        &UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1 * t),
        &Vector6::new(0.1 * t.cos(), 0.0, 0.0, 0.0, 0.0, 0.01 * t),
    );
    cdr(&msg).expect("cdr")
}

const ODOM_TOPIC: &str = "/odometry/filtered";

/// The odometry schema and channel (id 1), then `n` odometry messages, uncompressed records.
fn good_records(first: u32, n: u32) -> Vec<u8> {
    let mut out = schema(1, "nav_msgs/msg/Odometry");
    out.extend(channel(1, 1, ODOM_TOPIC.as_bytes()));
    for i in first..first + n {
        out.extend(message(1, u64::from(i) * 20_000_000, &odometry(i)));
    }
    out
}

/// An unknown record of `n` zero bytes: padding that costs nothing to pass over.
fn padding(n: usize) -> Vec<u8> {
    record(0x80, &vec![0; n])
}

// ---- the cases ----

#[test]
fn nested_chunks_are_damage_without_a_copy_per_level() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // Issue 24 item 1: a zstd chunk of 40 levels of uncompressed chunks around 60 MiB of
    // padding. Each level used to copy what it held: 40 x 60 MiB (2.4 GB).
    let mut nested = padding(60 * MIB);
    for _ in 0..40 {
        nested = chunk("", nested.len(), &nested);
    }
    assert!(nested.len() <= MAX_RECORD_BYTES);
    let mut body = zstd_chunk(&good_records(0, 50));
    body.extend(zstd_chunk(&nested));
    let bytes = file(&body);
    assert!(bytes.len() < 100_000, "{} bytes", bytes.len());
    let (result, peak, elapsed) = measured(&bytes);
    let recording = result.expect("what came before is kept");
    assert_eq!(recording.odometry(ODOM_TOPIC).len(), 50);
    let damage = recording.damage.expect("damage");
    assert!(damage.contains("a chunk inside a chunk"), "{damage}");
    // One unpacked chunk (60 MiB) and the small file: under 100 MiB.
    assert!(peak < 100 * MIB, "peak {} MiB", peak / MIB);
    assert!(elapsed < Duration::from_secs(10), "{elapsed:?}");
}

#[test]
fn metadata_and_long_names_in_compressed_chunks_are_not_kept() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // Issue 24 item 1: five zstd chunks each of 20 channels with a 900 KB topic and 30 metadata
    // records of 1 MiB; all used to be kept (240 MB from a small file).
    let mut body = zstd_chunk(&good_records(0, 50));
    let long_topic = vec![b'a'; 900_000];
    let value = vec![b'v'; MIB];
    for c in 0..5u16 {
        let mut records = schema(2, "std_msgs/msg/Float32");
        for k in 0..20 {
            records.extend(channel(100 + c * 20 + k, 2, &long_topic));
        }
        for k in 0..30 {
            records.extend(metadata(&format!("m{c}-{k}"), &value));
        }
        body.extend(zstd_chunk(&records));
    }
    // And 40 top-level metadata records of 100 KB: at most MAX_METADATA_BYTES of them kept.
    for k in 0..40 {
        body.extend(metadata(&format!("top-{k}"), &vec![b'x'; 100_000]));
    }
    let bytes = file(&body);
    assert!(bytes.len() < 6_000_000, "{} bytes", bytes.len());
    let (result, peak, elapsed) = measured(&bytes);
    let recording = result.expect("reads");
    assert_eq!(recording.damage, None);
    assert_eq!(recording.odometry(ODOM_TOPIC).len(), 50);
    let kept: usize = recording
        .metadata
        .iter()
        .map(|(name, m)| name.len() + m.values().map(String::len).sum::<usize>())
        .sum();
    assert!(kept <= MAX_METADATA_BYTES, "{kept}");
    assert!(
        recording
            .metadata
            .iter()
            .all(|(name, _)| name.starts_with("top-"))
    );
    assert!(
        recording.metadata_not_kept >= 30,
        "{}",
        recording.metadata_not_kept
    );
    assert!(
        recording
            .skipped_lines()
            .iter()
            .any(|l| l.contains("metadata records not kept")),
        "{:?}",
        recording.skipped_lines()
    );
    // One unpacked chunk (48 MB) and one parsed record at a time.
    assert!(peak < 100 * MIB, "peak {} MiB", peak / MIB);
    assert!(elapsed < Duration::from_secs(10), "{elapsed:?}");
}

#[test]
fn a_channel_with_a_long_topic_is_named_by_its_id() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut records = good_records(0, 3);
    records.extend(channel(7, 1, &vec![b't'; 5000]));
    records.extend(message(7, 0, &odometry(0)));
    let (result, _, _) = measured(&file(&zstd_chunk(&records)));
    let recording = result.expect("reads");
    let skipped = &recording.skipped["channel 7"];
    assert_eq!(skipped.count, 1);
    assert!(skipped.reason.contains("5000 bytes"), "{}", skipped.reason);
    assert!(recording.topics.keys().all(|t| t.len() < 100));
}

#[test]
fn a_million_odometry_messages_stop_at_the_decoded_budget() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // Issue 24 item 2: about a million odometry messages in zstd chunks (a few MB; they took
    // 2.5 GB decoded). One chunk of distinct messages, compressed once, repeated.
    let mut records = good_records(0, 0);
    let mut n = 0;
    while records.len() < 60 * MIB {
        records.extend(message(1, u64::from(n) * 20_000_000, &odometry(n)));
        n += 1;
    }
    let chunk = zstd_chunk(&records);
    let repeats = 1_050_000 / n + 1;
    let mut body = Vec::new();
    for _ in 0..repeats {
        body.extend_from_slice(&chunk);
    }
    let bytes = file(&body);
    eprintln!(
        "{} messages in {} bytes ({} per chunk of {} bytes)",
        n * repeats,
        bytes.len(),
        n,
        chunk.len()
    );
    let (result, peak, elapsed) = measured(&bytes);
    let recording = result.expect("what came before is kept");
    let damage = recording.damage.clone().expect("stopped at the budget");
    assert!(damage.contains("MAX_DECODED_BYTES"), "{damage}");
    let kept = recording.odometry(ODOM_TOPIC).len();

    let per_message = MAX_DECODED_BYTES / kept;
    assert!(
        (600..1200).contains(&per_message),
        "{kept} kept, {per_message} bytes each"
    );
    // The budget, and one chunk (60 MiB) with the reader's buffer.
    assert!(
        peak < MAX_DECODED_BYTES + 160 * MIB,
        "peak {} MiB",
        peak / MIB
    );
    assert!(elapsed < Duration::from_secs(60), "{elapsed:?}");
}

#[test]
fn a_decompression_bomb_stops_within_its_budget() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // Issue 24 item 10: zstd chunks of 64 MiB of tiny messages on an undeclared channel, each
    // a few KB compressed; walking them took about two minutes per MB of file.
    let mut tiny = Vec::new();
    while tiny.len() < MAX_RECORD_BYTES - 64 {
        tiny.extend(message(9, 0, b""));
    }
    let bomb = zstd_chunk(&tiny);
    let mut body = zstd_chunk(&good_records(0, 50));
    while body.len() < 1_000_000 {
        body.extend_from_slice(&bomb);
    }
    let bytes = file(&body);
    eprintln!(
        "{} bytes, {} of them per bomb chunk",
        bytes.len(),
        bomb.len()
    );
    let (result, peak, elapsed) = measured(&bytes);
    let recording = result.expect("what came before is kept");
    assert_eq!(recording.odometry(ODOM_TOPIC).len(), 50);
    let damage = recording.damage.expect("damage");
    assert!(damage.contains("decompression bomb"), "{damage}");
    assert!(peak < 100 * MIB, "peak {} MiB", peak / MIB);
    // It walks at most 256 MiB + 100 x 1 MB of records.
    assert!(elapsed < Duration::from_secs(30), "{elapsed:?}");
}

#[test]
fn a_corrupt_chunk_after_good_ones_keeps_them_and_names_its_offset() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // Issue 24 item 12: a zstd chunk whose data is not zstd, after two good chunks.
    let mut body = zstd_chunk(&good_records(0, 20));
    body.extend(zstd_chunk(&good_records(20, 20)));
    let offset = 8 + 9 + 4 + 4 + 4 + 7 + body.len();
    let garbage = vec![0x55; 1000];
    body.extend(chunk("zstd", 10_000, &garbage));
    body.extend(zstd_chunk(&good_records(40, 20)));
    let (result, _, _) = measured(&file(&body));
    let recording = result.expect("what came before is kept");
    assert_eq!(recording.odometry(ODOM_TOPIC).len(), 40);
    let damage = recording.damage.expect("damage");
    assert!(damage.contains(&format!("at byte {offset}")), "{damage}");
    assert!(damage.contains("zstd"), "{damage}");
}
