//! Reading ROS 2 recordings in MCAP: what `guppy sim --record` writes and what
//! `ros2 bag record -s mcap` writes (chunked or not; zstd, lz4 or uncompressed chunks), decoded
//! per topic with the guppy-msgs types.
//!
//! Decoded types (by the channel's schema name, `pkg/msg/Type`, message encoding `cdr`):
//! `nav_msgs/msg/Odometry`, `std_msgs/msg/Float32`, `geometry_msgs/msg/Twist`,
//! `geometry_msgs/msg/WrenchStamped`, `geometry_msgs/msg/PoseStamped`, `guppy_msgs/msg/State`.
//! CDR little or big endian
//! (the 4-byte encapsulation header says which). Every other message (another type, another
//! encoding, a payload that does not decode, a message on a channel never declared) is counted
//! and named per topic in [`Recording::skipped`], never an error.
//!
//! The file is read once, front to back, through the MCAP crate's streaming reader, which
//! hands over each record whole (a chunk too); a chunk is unpacked here (zstd or lz4 with the
//! declared size as a hard cap, the CRC checked when there is one) and its records walked with
//! every length checked against what is left (the crate's own chunk walk trusts an
//! uncompressed chunk's inner lengths, and a crafted one made it panic). Only the schema,
//! channel, message, chunk and metadata records are parsed; inside a chunk only schemas,
//! channels and messages (what MCAP allows there): a chunk inside a chunk is damage, anything
//! else is passed over.
//!
//! ## Memory and time
//! Nothing a file declares is allocated before it is checked, and what is kept has a budget
//! of its own, so the memory a file can cost does not depend on how it is shaped (nesting,
//! compression, repetition, many small records):
//! - the streaming reader buffers one record: at most [`MAX_RECORD_BYTES`] (a record over it
//!   is an error), in a buffer of at most about twice that;
//! - one chunk unpacked at a time, at most [`MAX_RECORD_BYTES`] (an uncompressed one is
//!   borrowed, not copied);
//! - a channel or metadata record is parsed only up to [`MAX_MAP_RECORD_BYTES`];
//! - the decoded messages hold at most [`MAX_DECODED_BYTES`]: their topics' vectors, grown
//!   here within that budget and counted at their capacity, and their strings' heap blocks
//!   (an allocator that copies a growing vector rather than remapping it, as glibc does for
//!   large blocks, holds its old block too for a moment);
//! - at most [`MAX_CHANNELS`] channels and schemas, their names kept up to
//!   [`MAX_NAME_BYTES`]; at most [`MAX_METADATA_BYTES`] of metadata; one entry per topic or
//!   undeclared channel id (at most 65 536) for skipped messages, its reason cut to 200 bytes.
//!
//! In all under 800 MiB at the very most (512 MiB for the decoded messages, 128 MiB
//! buffered, 64 MiB unpacked, some 30 MiB of names and maps), and a few times the file's
//! decoded messages for an ordinary recording. Time: chunks unpack to at most
//! [`MAX_UNPACKED_BASE_BYTES`] plus [`MAX_UNPACK_RATIO`] times the bytes read (a decompression
//! bomb is damage before it is unpacked), so the records walked are bounded by the file's
//! size. zstd unpacks a chunk in one pass into a buffer of its declared size, which is its
//! window: a frame asking for a larger window costs nothing more (tried with a 2^28 window).
//!
//! A message payload over [`MAX_MESSAGE_BYTES`] is skipped. A file that ends early or goes bad
//! after some messages (a recording cut by a power loss, a corrupt chunk) keeps what came
//! before, and [`Recording::damage`] says what went wrong at which byte.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::Read;
use std::path::Path;

use byteorder::{BigEndian, LittleEndian};
use guppy_msgs::geometry_msgs::{PoseStamped, Twist, WrenchStamped};
use guppy_msgs::guppy_msgs::State as VehicleStateMsg;
use guppy_msgs::nav_msgs::Odometry;
use guppy_msgs::std_msgs::Float32;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::de::DeserializeOwned;

/// The largest MCAP record accepted, and the most compressed chunk data buffered (bytes):
/// 64 MiB, far above rosbag2's and `guppy sim --record`'s chunks (under 1 MiB by default).
pub const MAX_RECORD_BYTES: usize = 64 << 20;
/// The largest message payload decoded (bytes); a larger one is skipped. The decoded types
/// take under 1 KiB.
pub const MAX_MESSAGE_BYTES: usize = 64 << 10;
/// The most the decoded messages may hold in memory (bytes: their vectors' capacity and their
/// strings, see the module docs): 512 MiB, about 650 000 odometry messages, over two hours of
/// the node's topics at 50 Hz. The
/// first message beyond it ends the reading, with a note in [`Recording::damage`]; what came
/// before is kept.
pub const MAX_DECODED_BYTES: usize = 512 << 20;
/// The most channels a file may declare.
pub const MAX_CHANNELS: usize = 10_000;
/// The largest channel or metadata record parsed (bytes): their key-value maps take several
/// times their size once parsed (rosbag2's take a few KiB). A larger channel record is damage,
/// a larger metadata record is not kept.
pub const MAX_MAP_RECORD_BYTES: usize = 1 << 20;
/// The longest topic or schema name kept (bytes; ROS 2 allows 255 characters). A channel
/// with a longer topic is named `channel <id>` and its messages skipped.
pub const MAX_NAME_BYTES: usize = 256;
/// The most the kept metadata may hold, all records together (bytes); later ones are counted
/// in [`Recording::metadata_not_kept`].
pub const MAX_METADATA_BYTES: usize = 1 << 20;
/// Chunks may unpack to this many bytes in all (256 MiB), plus [`MAX_UNPACK_RATIO`] times the
/// bytes of the file read so far; a chunk beyond is damage, found before it is unpacked.
pub const MAX_UNPACKED_BASE_BYTES: u64 = 256 << 20;
/// How many times the bytes read the chunks may unpack to beyond
/// [`MAX_UNPACKED_BASE_BYTES`]: 100, several times what zstd makes of ROS 2 messages (odometry
/// of changing values in 60 MiB chunks unpacks to about 12 times its size).
pub const MAX_UNPACK_RATIO: u64 = 100;

/// Why a recording could not be read at all.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BagError {
    /// The file could not be opened or read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The recording's path.
        path: std::path::PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// Not an MCAP file, or bad before its first message.
    #[error("{source_name}: not a readable MCAP file: {message}")]
    Mcap {
        /// File name.
        source_name: String,
        /// What the MCAP reader said.
        message: String,
    },
    /// More channels than [`MAX_CHANNELS`].
    #[error("{source_name}: more than {limit} channels")]
    TooManyChannels {
        /// File name.
        source_name: String,
        /// The limit.
        limit: usize,
    },
}

/// A message and when it was logged.
#[derive(Clone, Debug, PartialEq)]
pub struct Stamped<T> {
    /// The MCAP log time (ns; rosbag2: receive time, `guppy sim --record`: simulated time).
    pub log_time_ns: u64,
    /// The decoded message.
    pub message: T,
}

/// One topic's decoded messages, in file order.
#[derive(Clone, Debug, PartialEq)]
pub enum TopicData {
    /// `nav_msgs/msg/Odometry`.
    Odometry(Vec<Stamped<Odometry>>),
    /// `std_msgs/msg/Float32`.
    Float32(Vec<Stamped<Float32>>),
    /// `geometry_msgs/msg/Twist`.
    Twist(Vec<Stamped<Twist>>),
    /// `geometry_msgs/msg/WrenchStamped`.
    WrenchStamped(Vec<Stamped<WrenchStamped>>),
    /// `geometry_msgs/msg/PoseStamped`.
    PoseStamped(Vec<Stamped<PoseStamped>>),
    /// `guppy_msgs/msg/State` (the node's `/state`).
    State(Vec<Stamped<VehicleStateMsg>>),
}

impl TopicData {
    /// Number of messages.
    pub fn len(&self) -> usize {
        match self {
            Self::Odometry(v) => v.len(),
            Self::Float32(v) => v.len(),
            Self::Twist(v) => v.len(),
            Self::WrenchStamped(v) => v.len(),
            Self::PoseStamped(v) => v.len(),
            Self::State(v) => v.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Messages of one topic that were not decoded.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Skipped {
    /// The schema name (`pkg/msg/Type`), or `?` when the channel has none or is unknown.
    pub type_name: String,
    /// How many.
    pub count: u64,
    /// Why (the first such message's reason).
    pub reason: String,
}

/// What a recording holds, decoded.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Decoded messages by topic.
    pub topics: BTreeMap<String, TopicData>,
    /// Undecoded messages by topic (a channel id without a channel: `channel <id>`).
    pub skipped: BTreeMap<String, Skipped>,
    /// Metadata records (name, key-value map), in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Messages decoded.
    pub decoded: u64,
    /// What ended the file early, if it did not end cleanly or reading stopped at
    /// [`MAX_DECODED_BYTES`] (what came before is kept): what went wrong, and at which byte.
    pub damage: Option<String>,
    /// Metadata records not kept: over [`MAX_MAP_RECORD_BYTES`], or beyond
    /// [`MAX_METADATA_BYTES`] in all.
    pub metadata_not_kept: u64,
}

impl Recording {
    /// The odometry on `topic` (empty if absent or of another type).
    pub fn odometry(&self, topic: &str) -> &[Stamped<Odometry>] {
        match self.topics.get(topic) {
            Some(TopicData::Odometry(v)) => v,
            _ => &[],
        }
    }

    /// The `std_msgs/Float32` messages on `topic`.
    pub fn float32(&self, topic: &str) -> &[Stamped<Float32>] {
        match self.topics.get(topic) {
            Some(TopicData::Float32(v)) => v,
            _ => &[],
        }
    }

    /// The twists on `topic`.
    pub fn twist(&self, topic: &str) -> &[Stamped<Twist>] {
        match self.topics.get(topic) {
            Some(TopicData::Twist(v)) => v,
            _ => &[],
        }
    }

    /// The stamped wrenches on `topic`.
    pub fn wrench_stamped(&self, topic: &str) -> &[Stamped<WrenchStamped>] {
        match self.topics.get(topic) {
            Some(TopicData::WrenchStamped(v)) => v,
            _ => &[],
        }
    }

    /// The stamped poses on `topic`.
    pub fn pose_stamped(&self, topic: &str) -> &[Stamped<PoseStamped>] {
        match self.topics.get(topic) {
            Some(TopicData::PoseStamped(v)) => v,
            _ => &[],
        }
    }

    /// The vehicle states on `topic`.
    pub fn state(&self, topic: &str) -> &[Stamped<VehicleStateMsg>] {
        match self.topics.get(topic) {
            Some(TopicData::State(v)) => v,
            _ => &[],
        }
    }

    /// One line per skipped topic: `topic (type): N messages: reason`, control characters
    /// escaped; then one for the metadata records not kept, if any.
    pub fn skipped_lines(&self) -> Vec<String> {
        let mut lines: Vec<String> = self
            .skipped
            .iter()
            .map(|(topic, s)| {
                let line = format!(
                    "{topic} ({}): {} messages not used: {}",
                    s.type_name, s.count, s.reason
                );
                // Topic and type names come from the file: escaped, so none acts on a
                // terminal or breaks a line.
                guppy_msgs::printable::printable(&line).into_owned()
            })
            .collect();
        if self.metadata_not_kept > 0 {
            lines.push(format!(
                "{} metadata records not kept (over {} KiB each or {} KiB in all)",
                self.metadata_not_kept,
                MAX_MAP_RECORD_BYTES >> 10,
                MAX_METADATA_BYTES >> 10
            ));
        }
        lines
    }
}

/// The decodable types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Odometry,
    Float32,
    Twist,
    WrenchStamped,
    PoseStamped,
    State,
}

impl Kind {
    fn from_schema(name: &str) -> Option<Self> {
        // rosbag2 names `pkg/msg/Type`; accept the ROS 1 style `pkg/Type` too.
        let short = name.replacen("/msg/", "/", 1);
        match short.as_str() {
            "nav_msgs/Odometry" => Some(Self::Odometry),
            "std_msgs/Float32" => Some(Self::Float32),
            "geometry_msgs/Twist" => Some(Self::Twist),
            "geometry_msgs/WrenchStamped" => Some(Self::WrenchStamped),
            "geometry_msgs/PoseStamped" => Some(Self::PoseStamped),
            "guppy_msgs/State" => Some(Self::State),
            _ => None,
        }
    }
}

struct ChannelInfo {
    topic: String,
    type_name: String,
    /// Why its messages are not decoded, or the type they decode to.
    decoder: Result<Kind, String>,
}

/// Reads the recording at `path` (see the module docs).
pub fn read_recording(path: impl AsRef<Path>) -> Result<Recording, BagError> {
    let path = path.as_ref();
    let io_error = |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::open(path).map_err(io_error)?;
    read_recording_from(file, &path.display().to_string()).map_err(|e| match e {
        ReadError::Io(source) => io_error(source),
        ReadError::Bag(e) => e,
    })
}

/// [`read_recording`] from bytes in memory; `source_name` names them in errors.
pub fn parse_recording(bytes: &[u8], source_name: &str) -> Result<Recording, BagError> {
    read_recording_from(bytes, source_name).map_err(|e| match e {
        ReadError::Io(source) => BagError::Mcap {
            source_name: source_name.to_owned(),
            message: source.to_string(),
        },
        ReadError::Bag(e) => e,
    })
}

enum ReadError {
    Io(std::io::Error),
    Bag(BagError),
}

/// Why reading stopped before the end of the file.
enum Stop {
    /// The whole file is refused.
    Bag(BagError),
    /// What came before is kept; the text says what went wrong.
    Damage(String),
}

/// What the reader keeps, and what it has spent of its budgets.
struct State<'a> {
    source_name: &'a str,
    schemas: BTreeMap<u16, String>,
    channels: BTreeMap<u16, ChannelInfo>,
    recording: Recording,
    records: u64,
    /// Where in the file the top-level record being read starts (bytes).
    offset: u64,
    /// Bytes of the file read so far.
    read_bytes: u64,
    /// Bytes unpacked from chunks so far.
    unpacked_bytes: u64,
    /// What the decoded messages may still take (bytes, of [`MAX_DECODED_BYTES`]).
    budget_left: usize,
    /// Messages on channels no channel record declares, by channel id.
    undeclared: BTreeMap<u16, u64>,
    /// What the kept metadata holds (bytes, see [`MAX_METADATA_BYTES`]).
    metadata_bytes: usize,
}

fn read_recording_from(mut input: impl Read, source_name: &str) -> Result<Recording, ReadError> {
    let options = LinearReaderOptions::default()
        .with_record_length_limit(MAX_RECORD_BYTES)
        .with_emit_chunks(true);
    let mut reader = LinearReader::new_with_options(options);
    let mut state = State::new(source_name);
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                // Read in pieces of at most 1 MiB whatever the reader asks for.
                let buffer = reader.insert(need.min(1 << 20));
                let read = input.read(buffer).map_err(ReadError::Io)?;
                reader.notify_read(read);
                state.read_bytes += read as u64;
            }
            Ok(LinearReadEvent::Record { data, opcode }) => {
                let length = data.len() as u64;
                if let Err(stop) = state.file_record(opcode, data) {
                    return state.stopped(stop).map_err(ReadError::Bag);
                }
                // The opcode (1 byte) and the length (8 bytes) before the body.
                state.offset += 9 + length;
            }
            Err(e) => {
                return state
                    .stopped(Stop::Damage(e.to_string()))
                    .map_err(ReadError::Bag);
            }
        }
    }
    Ok(state.finish())
}

fn damage(error: mcap::McapError) -> Stop {
    Stop::Damage(error.to_string())
}

impl<'a> State<'a> {
    fn new(source_name: &'a str) -> Self {
        Self {
            source_name,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            recording: Recording::default(),
            records: 0,
            offset: MAGIC_BYTES,
            read_bytes: 0,
            unpacked_bytes: 0,
            budget_left: MAX_DECODED_BYTES,
            undeclared: BTreeMap::new(),
            metadata_bytes: 0,
        }
    }

    /// A file that went bad: an error before any message, else the messages so far, with
    /// where it went bad.
    fn stopped(mut self, stop: Stop) -> Result<Recording, BagError> {
        let message = match stop {
            Stop::Bag(error) => return Err(error),
            Stop::Damage(message) => message,
        };
        if self.recording.decoded == 0
            && self.recording.skipped.is_empty()
            && self.undeclared.is_empty()
        {
            return Err(BagError::Mcap {
                source_name: self.source_name.to_owned(),
                message,
            });
        }
        self.recording.damage = Some(format!(
            "after {} records, in the record at byte {}: {message}",
            self.records, self.offset
        ));
        Ok(self.finish())
    }

    /// A record of the file itself (not inside a chunk).
    fn file_record(&mut self, opcode: u8, data: &[u8]) -> Result<(), Stop> {
        match opcode {
            op::CHUNK => self.chunk(data),
            op::SCHEMA | op::CHANNEL | op::MESSAGE | op::METADATA => self.record(opcode, data),
            // The header, indexes, statistics, attachments and the footer: nothing is read
            // from them, so they are not parsed (what is not parsed allocates nothing).
            _ => {
                self.records += 1;
                Ok(())
            }
        }
    }

    /// A schema, channel, message or metadata record, its size checked before it is parsed.
    fn record(&mut self, opcode: u8, data: &[u8]) -> Result<(), Stop> {
        self.records += 1;
        // Their key-value maps take several times their size once parsed.
        if data.len() > MAX_MAP_RECORD_BYTES {
            if opcode == op::METADATA {
                self.recording.metadata_not_kept += 1;
                return Ok(());
            }
            if opcode == op::CHANNEL {
                return Err(Stop::Damage(format!(
                    "a channel record of {} bytes, over {MAX_MAP_RECORD_BYTES}",
                    data.len()
                )));
            }
        }
        if opcode == op::MESSAGE {
            return self.message_record(data);
        }
        let record = mcap::parse_record(opcode, data).map_err(damage)?;
        self.take(record)
    }

    /// A message record, parsed here: channel id (u16), sequence (u32), log and publish time
    /// (u64 ns), then the payload. The hot path of a file of tiny messages, so no allocation.
    fn message_record(&mut self, data: &[u8]) -> Result<(), Stop> {
        let Some((head, payload)) = data.split_first_chunk::<22>() else {
            return Err(Stop::Damage(format!(
                "a message record of {} bytes, shorter than its 22-byte header",
                data.len()
            )));
        };
        let channel_id = u16::from_le_bytes([head[0], head[1]]);
        let mut log_time = [0; 8];
        log_time.copy_from_slice(&head[6..14]);
        self.message(channel_id, u64::from_le_bytes(log_time), payload)
    }

    fn take(&mut self, record: Record<'_>) -> Result<(), Stop> {
        match record {
            Record::Schema { header, .. } => self.schema(header.id, header.name),
            Record::Channel(channel) => self.channel(&channel)?,
            Record::Metadata(metadata) => self.metadata(metadata),
            _ => {}
        }
        Ok(())
    }

    fn schema(&mut self, id: u16, name: String) {
        if self.schemas.len() >= MAX_CHANNELS && !self.schemas.contains_key(&id) {
            return;
        }
        let name = if name.len() > MAX_NAME_BYTES {
            format!("(a name of {} bytes)", name.len())
        } else {
            name
        };
        self.schemas.insert(id, name);
    }

    fn channel(&mut self, channel: &mcap::records::Channel) -> Result<(), Stop> {
        if self.channels.len() >= MAX_CHANNELS && !self.channels.contains_key(&channel.id) {
            return Err(Stop::Bag(BagError::TooManyChannels {
                source_name: self.source_name.to_owned(),
                limit: MAX_CHANNELS,
            }));
        }
        let info = self.channel_info(channel);
        self.channels.insert(channel.id, info);
        Ok(())
    }

    fn metadata(&mut self, metadata: mcap::records::Metadata) {
        let bytes = metadata.name.len()
            + metadata
                .metadata
                .iter()
                .map(|(k, v)| k.len() + v.len() + 2 * ALLOCATION_BYTES)
                .sum::<usize>();
        if self.metadata_bytes + bytes > MAX_METADATA_BYTES {
            self.recording.metadata_not_kept += 1;
            return;
        }
        self.metadata_bytes += bytes;
        self.recording
            .metadata
            .push((metadata.name, metadata.metadata));
    }

    /// A chunk: unpacked (within the decompression budget), then its records walked.
    fn chunk(&mut self, data: &[u8]) -> Result<(), Stop> {
        self.records += 1;
        let Record::Chunk { header, data } = mcap::parse_record(op::CHUNK, data).map_err(damage)?
        else {
            return Ok(());
        };
        // A chunk over the size cap is refused by unpack_chunk, naming the cap.
        if header.uncompressed_size <= MAX_RECORD_BYTES as u64 {
            self.unpack_budget(header.uncompressed_size)?;
        }
        let bytes = unpack_chunk(&header, &data).map_err(Stop::Damage)?;
        let in_chunk = |at: usize, message: String| {
            Stop::Damage(format!("at byte {at} of the chunk's records: {message}"))
        };
        for item in (ChunkRecords {
            rest: &bytes,
            at: 0,
        }) {
            let (at, opcode, body) = item.map_err(|(at, message)| in_chunk(at, message))?;
            match opcode {
                op::SCHEMA | op::CHANNEL | op::MESSAGE => {
                    self.record(opcode, body).map_err(|stop| match stop {
                        Stop::Damage(message) => in_chunk(at, message),
                        bag => bag,
                    })?;
                }
                // Walking it would copy what it holds again, at every level of nesting.
                op::CHUNK => {
                    return Err(in_chunk(
                        at,
                        "a chunk inside a chunk (chunks hold schemas, channels and messages)"
                            .to_owned(),
                    ));
                }
                // What MCAP does not allow in a chunk (metadata, ...) is passed over unparsed.
                _ => self.records += 1,
            }
        }
        Ok(())
    }

    /// Refuses a chunk that would take the bytes unpacked over [`MAX_UNPACKED_BASE_BYTES`] plus
    /// [`MAX_UNPACK_RATIO`] times the bytes read, before it is unpacked: what a chunk holds is
    /// walked record by record, so this bounds the time a file can cost per byte.
    fn unpack_budget(&mut self, declared: u64) -> Result<(), Stop> {
        let allowed = MAX_UNPACKED_BASE_BYTES.saturating_add(MAX_UNPACK_RATIO * self.read_bytes);
        let total = self.unpacked_bytes.saturating_add(declared);
        if total > allowed {
            return Err(Stop::Damage(format!(
                "the chunks would unpack to {total} bytes, over {allowed} ({} MiB plus \
                 {MAX_UNPACK_RATIO} times the {} bytes read): a decompression bomb",
                MAX_UNPACKED_BASE_BYTES >> 20,
                self.read_bytes
            )));
        }
        self.unpacked_bytes = total;
        Ok(())
    }

    fn channel_info(&self, channel: &mcap::records::Channel) -> ChannelInfo {
        let type_name = self.schemas.get(&channel.schema_id).cloned();
        let decoder = match (&type_name, channel.message_encoding.as_str()) {
            (None, _) => Err(format!("schema {} not declared", channel.schema_id)),
            (Some(_), encoding) if encoding != "cdr" => Err(format!(
                "message encoding {:?}, not cdr",
                quote(encoding, MAX_NAME_BYTES)
            )),
            (Some(name), _) => Kind::from_schema(name).ok_or_else(|| "type not read".to_owned()),
        };
        let (topic, decoder) = if channel.topic.len() > MAX_NAME_BYTES {
            let reason = format!(
                "a topic name of {} bytes, over {MAX_NAME_BYTES}",
                channel.topic.len()
            );
            (format!("channel {}", channel.id), Err(reason))
        } else {
            (channel.topic.clone(), decoder)
        };
        ChannelInfo {
            topic,
            type_name: type_name.unwrap_or_else(|| "?".to_owned()),
            decoder,
        }
    }

    fn message(&mut self, channel_id: u16, log_time_ns: u64, data: &[u8]) -> Result<(), Stop> {
        let Some(channel) = self.channels.get(&channel_id) else {
            // Counted by id here (a bomb of them costs no allocation each), named at the end.
            *self.undeclared.entry(channel_id).or_insert(0) += 1;
            return Ok(());
        };
        let decoded = channel.decoder.clone().and_then(|kind| {
            if data.len() > MAX_MESSAGE_BYTES {
                return Err(format!(
                    "payload of {} bytes, over {MAX_MESSAGE_BYTES}",
                    data.len()
                ));
            }
            decode(kind, log_time_ns, data)
        });
        let reason = match decoded {
            Ok(message) => {
                let heap = heap_bytes(&message);
                let pushed = match self.budget_left.checked_sub(heap) {
                    Some(left) => {
                        self.budget_left = left;
                        push(
                            &mut self.recording.topics,
                            &channel.topic,
                            message,
                            &mut self.budget_left,
                        )
                    }
                    None => Err(PushError::Full),
                };
                match pushed {
                    Ok(()) => {
                        self.recording.decoded += 1;
                        return Ok(());
                    }
                    Err(PushError::Full) => return Err(self.full()),
                    Err(PushError::Mismatch) => {
                        "a second channel of another type on this topic".to_owned()
                    }
                }
            }
            Err(reason) => reason,
        };
        skip(
            &mut self.recording.skipped,
            &channel.topic,
            &channel.type_name,
            || quote(&reason, MAX_REASON_BYTES),
        );
        Ok(())
    }

    fn full(&self) -> Stop {
        Stop::Damage(format!(
            "the decoded messages reached {} MiB (MAX_DECODED_BYTES) after {} messages; the \
             rest is not read: split the recording",
            MAX_DECODED_BYTES >> 20,
            self.recording.decoded
        ))
    }

    /// The messages on undeclared channels, into [`Recording::skipped`].
    fn finish(mut self) -> Recording {
        for (id, count) in std::mem::take(&mut self.undeclared) {
            let entry = self
                .recording
                .skipped
                .entry(format!("channel {id}"))
                .or_insert_with(|| Skipped {
                    type_name: "?".to_owned(),
                    count: 0,
                    reason: "no channel record declares it".to_owned(),
                });
            entry.count += count;
        }
        self.recording
    }
}

/// The MCAP magic at the start of the file (bytes).
const MAGIC_BYTES: u64 = 8;
/// What the allocator adds to each heap block, about (bytes): counted in the budgets so that
/// many small strings cannot hold more than they are charged.
const ALLOCATION_BYTES: usize = 16;
/// The longest reason kept for a topic's skipped messages (bytes).
const MAX_REASON_BYTES: usize = 200;

/// The MCAP opcodes read here.
mod op {
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const METADATA: u8 = 0x0C;
}

/// `text` cut to at most `limit` bytes (at a character boundary), `...` marking a cut.
fn quote(text: &str, limit: usize) -> String {
    if text.len() <= limit {
        return text.to_owned();
    }
    let mut end = limit;
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}...", &text[..end])
}

/// What a decoded message holds on the heap beyond its place in its topic's vector (bytes):
/// its strings, with the allocator's overhead.
fn heap_bytes(message: &Decoded) -> usize {
    fn string(s: &String) -> usize {
        if s.capacity() == 0 {
            0
        } else {
            s.capacity() + ALLOCATION_BYTES
        }
    }
    match message {
        Decoded::Odometry(m) => {
            string(&m.message.header.frame_id) + string(&m.message.child_frame_id)
        }
        Decoded::WrenchStamped(m) => string(&m.message.header.frame_id),
        Decoded::PoseStamped(m) => string(&m.message.header.frame_id),
        Decoded::Float32(_) | Decoded::Twist(_) | Decoded::State(_) => 0,
    }
}

/// A chunk's records, uncompressed: at most the declared size, which is at most
/// [`MAX_RECORD_BYTES`]; checked against the declared CRC when it is not 0. An uncompressed
/// chunk is borrowed, not copied.
fn unpack_chunk<'d>(
    header: &mcap::records::ChunkHeader,
    data: &'d [u8],
) -> Result<Cow<'d, [u8]>, String> {
    let size = usize::try_from(header.uncompressed_size)
        .ok()
        .filter(|&n| n <= MAX_RECORD_BYTES)
        .ok_or_else(|| {
            format!(
                "a chunk declares {} bytes uncompressed, over {MAX_RECORD_BYTES}",
                header.uncompressed_size
            )
        })?;
    let bytes = match header.compression.as_str() {
        "" => Cow::Borrowed(data),
        "zstd" => Cow::Owned(unzstd(data, size).map_err(|e| format!("zstd chunk: {e}"))?),
        "lz4" => {
            let mut out = Vec::new();
            lz4::Decoder::new(data)
                .and_then(|d| d.take(size as u64 + 1).read_to_end(&mut out))
                .map_err(|e| format!("lz4 chunk: {e}"))?;
            Cow::Owned(out)
        }
        other => {
            return Err(format!(
                "chunk compression {:?} (zstd, lz4 or none)",
                quote(other, MAX_NAME_BYTES)
            ));
        }
    };
    if bytes.len() != size {
        return Err(format!(
            "a chunk holds {} bytes uncompressed, its header says {size}",
            bytes.len()
        ));
    }
    if header.uncompressed_crc != 0 && crc32fast::hash(&bytes) != header.uncompressed_crc {
        return Err("a chunk's CRC does not match its records".to_owned());
    }
    Ok(bytes)
}

/// Unpacks zstd frames into at most `size` bytes, in one pass: the output buffer is the
/// window, so no window buffer of the frame's declared size is allocated.
fn unzstd(data: &[u8], size: usize) -> std::io::Result<Vec<u8>> {
    zstd::bulk::decompress(data, size)
}

/// The records of an unpacked chunk: opcode (1 byte), length (8 bytes, little endian), body;
/// each as (where it starts in the chunk, opcode, body). A length beyond what is left is an
/// error, with where it starts.
struct ChunkRecords<'a> {
    rest: &'a [u8],
    at: usize,
}

impl<'a> Iterator for ChunkRecords<'a> {
    type Item = Result<(usize, u8, &'a [u8]), (usize, String)>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        let at = self.at;
        let Some((head, body)) = self.rest.split_first_chunk::<9>() else {
            self.rest = &[];
            return Some(Err((
                at,
                "the chunk ends inside a record header".to_owned(),
            )));
        };
        let opcode = head[0];
        let mut length = [0; 8];
        length.copy_from_slice(&head[1..]);
        let length = u64::from_le_bytes(length);
        let Some(n) = usize::try_from(length).ok().filter(|&n| n <= body.len()) else {
            self.rest = &[];
            return Some(Err((
                at,
                format!(
                    "a record in a chunk declares {length} bytes, {} are left",
                    body.len()
                ),
            )));
        };
        let (data, rest) = body.split_at(n);
        self.rest = rest;
        self.at += 9 + n;
        Some(Ok((at, opcode, data)))
    }
}

/// Counts a skipped message; the reason is made only for a topic's first.
fn skip(
    skipped: &mut BTreeMap<String, Skipped>,
    topic: &str,
    type_name: &str,
    reason: impl FnOnce() -> String,
) {
    if let Some(entry) = skipped.get_mut(topic) {
        entry.count += 1;
        return;
    }
    skipped.insert(
        topic.to_owned(),
        Skipped {
            type_name: type_name.to_owned(),
            count: 1,
            reason: reason(),
        },
    );
}

/// One decoded message, before it joins its topic (moved once, so its size does not matter).
#[allow(clippy::large_enum_variant)]
enum Decoded {
    Odometry(Stamped<Odometry>),
    Float32(Stamped<Float32>),
    Twist(Stamped<Twist>),
    WrenchStamped(Stamped<WrenchStamped>),
    PoseStamped(Stamped<PoseStamped>),
    State(Stamped<VehicleStateMsg>),
}

fn decode(kind: Kind, log_time_ns: u64, data: &[u8]) -> Result<Decoded, String> {
    fn at<T: DeserializeOwned>(log_time_ns: u64, data: &[u8]) -> Result<Stamped<T>, String> {
        Ok(Stamped {
            log_time_ns,
            message: cdr_body(data)?,
        })
    }
    Ok(match kind {
        Kind::Odometry => Decoded::Odometry(at(log_time_ns, data)?),
        Kind::Float32 => Decoded::Float32(at(log_time_ns, data)?),
        Kind::Twist => Decoded::Twist(at(log_time_ns, data)?),
        Kind::WrenchStamped => Decoded::WrenchStamped(at(log_time_ns, data)?),
        Kind::PoseStamped => Decoded::PoseStamped(at(log_time_ns, data)?),
        Kind::State => Decoded::State(at(log_time_ns, data)?),
    })
}

/// Decodes a ROS 2 CDR payload: the encapsulation header (plain CDR, big or little endian),
/// then the body.
pub fn cdr_body<T: DeserializeOwned>(data: &[u8]) -> Result<T, String> {
    let Some((header, body)) = data.split_first_chunk::<4>() else {
        return Err(format!("{} bytes: shorter than the CDR header", data.len()));
    };
    let decoded = match [header[0], header[1]] {
        [0, 0] => cdr_encoding::from_bytes::<T, BigEndian>(body),
        [0, 1] => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        other => {
            return Err(format!(
                "CDR representation {other:02x?} is not plain CDR (00 00 or 00 01)"
            ));
        }
    };
    decoded
        .map(|(message, _)| message)
        .map_err(|e| format!("CDR: {e}"))
}

/// Why a message was not appended.
enum PushError {
    /// Its topic holds another type.
    Mismatch,
    /// The decoded messages' budget has no room for it.
    Full,
}

/// Appends `message` to its topic (a topic keeps the type of its first message), each vector
/// grown by hand so that all their capacities together stay within `budget` (bytes left).
fn push(
    topics: &mut BTreeMap<String, TopicData>,
    topic: &str,
    message: Decoded,
    budget: &mut usize,
) -> Result<(), PushError> {
    if !topics.contains_key(topic) {
        let empty = match &message {
            Decoded::Odometry(_) => TopicData::Odometry(Vec::new()),
            Decoded::Float32(_) => TopicData::Float32(Vec::new()),
            Decoded::Twist(_) => TopicData::Twist(Vec::new()),
            Decoded::WrenchStamped(_) => TopicData::WrenchStamped(Vec::new()),
            Decoded::PoseStamped(_) => TopicData::PoseStamped(Vec::new()),
            Decoded::State(_) => TopicData::State(Vec::new()),
        };
        let cost = topic.len() + ALLOCATION_BYTES + std::mem::size_of::<TopicData>();
        *budget = budget.checked_sub(cost).ok_or(PushError::Full)?;
        topics.insert(topic.to_owned(), empty);
    }
    let Some(data) = topics.get_mut(topic) else {
        return Err(PushError::Mismatch);
    };
    match (data, message) {
        (TopicData::Odometry(v), Decoded::Odometry(m)) => push_within(v, m, budget),
        (TopicData::Float32(v), Decoded::Float32(m)) => push_within(v, m, budget),
        (TopicData::Twist(v), Decoded::Twist(m)) => push_within(v, m, budget),
        (TopicData::WrenchStamped(v), Decoded::WrenchStamped(m)) => push_within(v, m, budget),
        (TopicData::PoseStamped(v), Decoded::PoseStamped(m)) => push_within(v, m, budget),
        (TopicData::State(v), Decoded::State(m)) => push_within(v, m, budget),
        _ => Err(PushError::Mismatch),
    }
}

/// Pushes `item`, growing a full `items` by its length (at least 16), or by what `budget`
/// (bytes) has room for, and charging the budget what it grew.
fn push_within<T>(items: &mut Vec<T>, item: T, budget: &mut usize) -> Result<(), PushError> {
    if items.len() == items.capacity() {
        let size = std::mem::size_of::<T>().max(1);
        let more = items.capacity().max(16).min(*budget / size);
        if more == 0 {
            return Err(PushError::Full);
        }
        let before = items.capacity();
        items.reserve_exact(more);
        let grown = (items.capacity() - before) * size;
        *budget = budget.saturating_sub(grown);
    }
    items.push(item);
    Ok(())
}
