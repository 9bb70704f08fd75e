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
//! hands over each chunk whole; the chunk is unpacked here (zstd or lz4 with the declared size
//! as a hard cap, the CRC checked when there is one) and its records walked with every length
//! checked against what is left (the crate's own chunk walk trusts an uncompressed chunk's
//! inner lengths, and a crafted one made it panic). Nothing a file declares is allocated
//! before it is checked: a record (or a chunk's compressed data)
//! over [`MAX_RECORD_BYTES`] is an error, a message payload over [`MAX_MESSAGE_BYTES`] is
//! skipped, at most [`MAX_MESSAGES`] messages are kept and at most [`MAX_CHANNELS`] channels
//! declared. A file that ends early or goes bad after some messages (a recording cut by a power
//! loss) keeps what came before, and [`Recording::damage`] says what went wrong where.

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
/// The most messages kept (decoded), over all topics: about 9 hours of the node's topics at
/// 50 Hz. Beyond it the file is refused ([`BagError::TooManyMessages`]).
pub const MAX_MESSAGES: usize = 20_000_000;
/// The most channels a file may declare.
pub const MAX_CHANNELS: usize = 10_000;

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
    /// More messages than [`MAX_MESSAGES`].
    #[error("{source_name}: more than {limit} messages; split the recording")]
    TooManyMessages {
        /// File name.
        source_name: String,
        /// The limit.
        limit: usize,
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
    /// What ended the file early, if it did not end cleanly (what came before is kept).
    pub damage: Option<String>,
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
    /// escaped.
    pub fn skipped_lines(&self) -> Vec<String> {
        self.skipped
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
            .collect()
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

struct State<'a> {
    source_name: &'a str,
    schemas: BTreeMap<u16, String>,
    channels: BTreeMap<u16, ChannelInfo>,
    recording: Recording,
    records: u64,
}

fn read_recording_from(mut input: impl Read, source_name: &str) -> Result<Recording, ReadError> {
    let options = LinearReaderOptions::default()
        .with_record_length_limit(MAX_RECORD_BYTES)
        .with_emit_chunks(true);
    let mut reader = LinearReader::new_with_options(options);
    let mut state = State {
        source_name,
        schemas: BTreeMap::new(),
        channels: BTreeMap::new(),
        recording: Recording::default(),
        records: 0,
    };
    while let Some(event) = reader.next_event() {
        let outcome = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                // Read in pieces of at most 1 MiB whatever the reader asks for.
                let buffer = reader.insert(need.min(1 << 20));
                let read = input.read(buffer).map_err(ReadError::Io)?;
                reader.notify_read(read);
                Ok(())
            }
            Ok(LinearReadEvent::Record { data, opcode }) => {
                match mcap::parse_record(opcode, data) {
                    Ok(record) => state.take(record).map_err(ReadError::Bag),
                    Err(e) => return state.damaged(e.to_string()).map_err(ReadError::Bag),
                }
            }
            Err(e) => return state.damaged(e.to_string()).map_err(ReadError::Bag),
        };
        outcome?;
    }
    Ok(state.recording)
}

impl State<'_> {
    /// A file that went bad: an error before any message, else the messages so far.
    fn damaged(mut self, message: String) -> Result<Recording, BagError> {
        if self.recording.decoded == 0 && self.recording.skipped.is_empty() {
            return Err(BagError::Mcap {
                source_name: self.source_name.to_owned(),
                message,
            });
        }
        self.recording.damage = Some(format!("after {} records: {message}", self.records));
        Ok(self.recording)
    }

    fn take(&mut self, record: Record<'_>) -> Result<(), BagError> {
        self.records += 1;
        match record {
            Record::Schema { header, .. } if self.schemas.len() < MAX_CHANNELS => {
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(channel) => {
                if self.channels.len() >= MAX_CHANNELS && !self.channels.contains_key(&channel.id) {
                    return Err(BagError::TooManyChannels {
                        source_name: self.source_name.to_owned(),
                        limit: MAX_CHANNELS,
                    });
                }
                let info = self.channel_info(&channel);
                self.channels.insert(channel.id, info);
            }
            Record::Message { header, data } => {
                if self.recording.decoded as usize >= MAX_MESSAGES {
                    return Err(BagError::TooManyMessages {
                        source_name: self.source_name.to_owned(),
                        limit: MAX_MESSAGES,
                    });
                }
                self.message(header.channel_id, header.log_time, &data);
            }
            Record::Chunk { header, data } => {
                let bytes = unpack_chunk(&header, &data).map_err(|message| BagError::Mcap {
                    source_name: self.source_name.to_owned(),
                    message,
                })?;
                for record in (ChunkRecords { rest: &bytes }) {
                    let record = record.map_err(|message| BagError::Mcap {
                        source_name: self.source_name.to_owned(),
                        message,
                    })?;
                    self.take(record)?;
                }
            }
            Record::Metadata(metadata) if self.recording.metadata.len() < MAX_CHANNELS => {
                self.recording
                    .metadata
                    .push((metadata.name, metadata.metadata));
            }
            _ => {}
        }
        Ok(())
    }

    fn channel_info(&self, channel: &mcap::records::Channel) -> ChannelInfo {
        let type_name = self.schemas.get(&channel.schema_id).cloned();
        let decoder = match (&type_name, channel.message_encoding.as_str()) {
            (None, _) => Err(format!("schema {} not declared", channel.schema_id)),
            (Some(_), encoding) if encoding != "cdr" => {
                Err(format!("message encoding {encoding:?}, not cdr"))
            }
            (Some(name), _) => Kind::from_schema(name).ok_or_else(|| "type not read".to_owned()),
        };
        ChannelInfo {
            topic: channel.topic.clone(),
            type_name: type_name.unwrap_or_else(|| "?".to_owned()),
            decoder,
        }
    }

    fn message(&mut self, channel_id: u16, log_time_ns: u64, data: &[u8]) {
        let Some(channel) = self.channels.get(&channel_id) else {
            skip(
                &mut self.recording.skipped,
                &format!("channel {channel_id}"),
                "?",
                "no channel record declares it".to_owned(),
            );
            return;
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
        let pushed =
            decoded.and_then(|message| push(&mut self.recording.topics, &channel.topic, message));
        match pushed {
            Ok(()) => self.recording.decoded += 1,
            Err(reason) => skip(
                &mut self.recording.skipped,
                &channel.topic,
                &channel.type_name,
                reason,
            ),
        }
    }
}

/// A chunk's records, uncompressed: at most the declared size, which is at most
/// [`MAX_RECORD_BYTES`]; checked against the declared CRC when it is not 0.
fn unpack_chunk(header: &mcap::records::ChunkHeader, data: &[u8]) -> Result<Vec<u8>, String> {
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
        "" => data.to_vec(),
        "zstd" => zstd::bulk::decompress(data, size).map_err(|e| format!("zstd chunk: {e}"))?,
        "lz4" => {
            let mut out = Vec::new();
            lz4::Decoder::new(data)
                .and_then(|d| d.take(size as u64 + 1).read_to_end(&mut out))
                .map_err(|e| format!("lz4 chunk: {e}"))?;
            out
        }
        other => return Err(format!("chunk compression {other:?} (zstd, lz4 or none)")),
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

/// The records of an unpacked chunk: opcode (1 byte), length (8 bytes, little endian), body;
/// a length beyond what is left is an error.
struct ChunkRecords<'a> {
    rest: &'a [u8],
}

impl<'a> Iterator for ChunkRecords<'a> {
    type Item = Result<Record<'a>, String>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        let Some((head, body)) = self.rest.split_first_chunk::<9>() else {
            self.rest = &[];
            return Some(Err("a chunk ends inside a record header".to_owned()));
        };
        let opcode = head[0];
        let mut length = [0; 8];
        length.copy_from_slice(&head[1..]);
        let length = u64::from_le_bytes(length);
        let Some(n) = usize::try_from(length).ok().filter(|&n| n <= body.len()) else {
            self.rest = &[];
            return Some(Err(format!(
                "a record in a chunk declares {length} bytes, {} are left",
                body.len()
            )));
        };
        let (data, rest) = body.split_at(n);
        self.rest = rest;
        Some(mcap::parse_record(opcode, data).map_err(|e| e.to_string()))
    }
}

fn skip(skipped: &mut BTreeMap<String, Skipped>, topic: &str, type_name: &str, reason: String) {
    skipped
        .entry(topic.to_owned())
        .or_insert_with(|| Skipped {
            type_name: type_name.to_owned(),
            count: 0,
            reason,
        })
        .count += 1;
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

/// Appends `message` to its topic; a topic keeps the type of its first message.
fn push(
    topics: &mut BTreeMap<String, TopicData>,
    topic: &str,
    message: Decoded,
) -> Result<(), String> {
    let data = topics
        .entry(topic.to_owned())
        .or_insert_with(|| match &message {
            Decoded::Odometry(_) => TopicData::Odometry(Vec::new()),
            Decoded::Float32(_) => TopicData::Float32(Vec::new()),
            Decoded::Twist(_) => TopicData::Twist(Vec::new()),
            Decoded::WrenchStamped(_) => TopicData::WrenchStamped(Vec::new()),
            Decoded::PoseStamped(_) => TopicData::PoseStamped(Vec::new()),
            Decoded::State(_) => TopicData::State(Vec::new()),
        });
    match (data, message) {
        (TopicData::Odometry(v), Decoded::Odometry(m)) => v.push(m),
        (TopicData::Float32(v), Decoded::Float32(m)) => v.push(m),
        (TopicData::Twist(v), Decoded::Twist(m)) => v.push(m),
        (TopicData::WrenchStamped(v), Decoded::WrenchStamped(m)) => v.push(m),
        (TopicData::PoseStamped(v), Decoded::PoseStamped(m)) => v.push(m),
        (TopicData::State(v), Decoded::State(m)) => v.push(m),
        _ => return Err("a second channel of another type on this topic".to_owned()),
    }
    Ok(())
}
