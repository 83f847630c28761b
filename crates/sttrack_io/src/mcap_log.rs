//! ROS 2 MCAP logs: trajectories from `nav_msgs/msg/Odometry` and `sensor_msgs/msg/NavSatFix`
//! messages (CDR-encoded).
//!
//! - **Odometry**: time = header stamp (integer nanoseconds), position = `pose.pose.position`
//!   (x east, y north in the odometry frame, expected ENU), heading = yaw of
//!   `pose.pose.orientation`, speed = `twist.twist.linear.x` (forward speed in the child frame).
//! - **NavSatFix**: latitude/longitude converted to local ENU (WGS-84) about the given origin or the
//!   first fix; speed and heading derived from the positions. Fixes with status −1 (no fix) are skipped.

use byteorder::{BigEndian, LittleEndian};
use mcap::records::{Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReaderOptions};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use sttrack::Timestamp;
use sttrack::trajectory::{Sample, Trajectory, TrajectoryError};
use thiserror::Error;

use crate::trajectory_csv::GeoOrigin;

/// Why a trajectory could not be read from an MCAP log.
#[derive(Debug, Error)]
pub enum McapError {
    /// I/O failure.
    #[error("{path}: {cause}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        cause: std::io::Error,
    },
    /// The MCAP container is broken.
    #[error("{path}: not a readable MCAP file: {message}")]
    Container {
        /// File.
        path: PathBuf,
        /// What the MCAP reader said.
        message: String,
    },
    /// No usable topic.
    #[error("{path}: {message}")]
    Topic {
        /// File.
        path: PathBuf,
        /// What is wrong, with the topics that are there.
        message: String,
    },
    /// A message could not be decoded.
    #[error("{path}: topic {topic}, message {index}: {message}")]
    Message {
        /// File.
        path: PathBuf,
        /// Topic.
        topic: String,
        /// 0-based message index on the topic.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// The messages do not form a valid trajectory.
    #[error("{path}: topic {topic}: {cause}")]
    Trajectory {
        /// File.
        path: PathBuf,
        /// Topic.
        topic: String,
        /// Cause.
        cause: TrajectoryError,
    },
}

/// The message type a topic was read as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum TopicKind {
    /// `nav_msgs/msg/Odometry`.
    Odometry,
    /// `sensor_msgs/msg/NavSatFix`.
    NavSatFix,
}

/// What was read.
#[derive(Debug, Clone, Serialize)]
pub struct McapInfo {
    /// Topic read.
    pub topic: String,
    /// Its message type.
    pub kind: TopicKind,
    /// Messages used.
    pub messages: usize,
    /// ENU origin for a NavSatFix topic.
    pub origin: Option<GeoOrigin>,
}

#[derive(Deserialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}

#[derive(Deserialize)]
struct Header {
    stamp: Time,
    #[allow(dead_code)]
    frame_id: String,
}

#[derive(Deserialize)]
struct Point {
    x: f64,
    y: f64,
    #[allow(dead_code)]
    z: f64,
}

#[derive(Deserialize)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Deserialize)]
struct Pose {
    position: Point,
    orientation: Quaternion,
}

/// A fixed-size array of `N` doubles (serde derives stop at 32 elements).
struct Doubles<const N: usize>;

impl<'de, const N: usize> Deserialize<'de> for Doubles<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<const N: usize>;
        impl<'de, const N: usize> Visitor<'de> for V<N> {
            type Value = Doubles<N>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{N} doubles")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                for i in 0..N {
                    let _: f64 = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                Ok(Doubles)
            }
        }
        d.deserialize_tuple(N, V::<N>)
    }
}

#[derive(Deserialize)]
struct PoseWithCovariance {
    pose: Pose,
    #[allow(dead_code)]
    covariance: Doubles<36>,
}

#[derive(Deserialize)]
struct Vector3 {
    x: f64,
    #[allow(dead_code)]
    y: f64,
    #[allow(dead_code)]
    z: f64,
}

#[derive(Deserialize)]
struct Twist {
    linear: Vector3,
    #[allow(dead_code)]
    angular: Vector3,
}

#[derive(Deserialize)]
struct TwistWithCovariance {
    twist: Twist,
    #[allow(dead_code)]
    covariance: Doubles<36>,
}

#[derive(Deserialize)]
struct Odometry {
    header: Header,
    #[allow(dead_code)]
    child_frame_id: String,
    pose: PoseWithCovariance,
    twist: TwistWithCovariance,
}

#[derive(Deserialize)]
struct NavSatStatus {
    status: i8,
    #[allow(dead_code)]
    service: u16,
}

#[derive(Deserialize)]
struct NavSatFix {
    header: Header,
    status: NavSatStatus,
    latitude: f64,
    longitude: f64,
    altitude: f64,
}

/// Topics with their schema names (in order of first appearance) and the messages of `topic`
/// (all topics when `None`) as (topic, log time ns, payload).
type Scan = (Vec<(String, String)>, Vec<(String, i64, Vec<u8>)>);

fn scan(bytes: &[u8], topic: Option<&str>) -> Result<Scan, String> {
    let largest_chunk = check_chunk_sizes(bytes)?;
    // No record can be longer than the file or the largest (already bounded) uncompressed chunk,
    // so the reader never reserves more than that for a corrupt record length.
    let limit = usize::try_from(largest_chunk)
        .unwrap_or(usize::MAX)
        .max(bytes.len());
    let options = LinearReaderOptions::default().with_record_length_limit(limit);
    let mut reader = mcap::sans_io::LinearReader::new_with_options(options);
    let mut channels = mcap::read::ChannelAccumulator::default();
    let mut topics: Vec<(String, String)> = Vec::new();
    let mut messages: Vec<(String, i64, Vec<u8>)> = Vec::new();
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        let (opcode, data) = match event.map_err(|e| e.to_string())? {
            LinearReadEvent::ReadRequest(need) => {
                let (now, later) = rest.split_at(need.min(rest.len()));
                reader.insert(now.len()).copy_from_slice(now);
                reader.notify_read(now.len());
                rest = later;
                continue;
            }
            LinearReadEvent::Record { opcode, data } => (opcode, data),
        };
        // Only schemas, channels and messages are parsed: mcap 0.26's `parse_record` slices a
        // short attachment body without checking (a panic found by fuzzing), and attachments,
        // metadata and indexes are not needed here.
        if !matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
            continue;
        }
        check_record_strings(opcode, data)?;
        let e = |e: mcap::McapError| e.to_string();
        match mcap::parse_record(opcode, data).map_err(e)? {
            Record::Schema { header, data } => channels
                .add_schema(header, std::borrow::Cow::Owned(data.into_owned()))
                .map_err(e)?,
            Record::Channel(c) => channels.add_channel(c).map_err(e)?,
            Record::Message { header, data } => {
                let channel = channels.get(header.channel_id).ok_or_else(|| {
                    format!(
                        "message {} on unknown channel {}",
                        header.sequence, header.channel_id
                    )
                })?;
                let schema = channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default();
                if !topics.iter().any(|(t, _)| *t == channel.topic) {
                    topics.push((channel.topic.clone(), schema));
                }
                if topic.is_none_or(|t| t == channel.topic) {
                    #[allow(clippy::cast_possible_wrap)]
                    messages.push((
                        channel.topic.clone(),
                        header.log_time as i64,
                        data.into_owned(),
                    ));
                }
            }
            _ => {}
        }
    }
    Ok((topics, messages))
}

/// Largest uncompressed chunk accepted, bytes.
const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// Largest accepted ratio of a chunk's uncompressed to compressed size (chunks up to
/// [`MIN_CHUNK_CAP_BYTES`] are accepted whatever their ratio).
const MAX_CHUNK_RATIO: u64 = 1000;

/// Chunks up to this uncompressed size are accepted whatever their compressed size, bytes.
const MIN_CHUNK_CAP_BYTES: u64 = 1 << 20;

fn u64_at(bytes: &[u8], i: usize) -> Option<u64> {
    bytes
        .get(i..i.checked_add(8)?)
        .and_then(|b| b.try_into().ok())
        .map(u64::from_le_bytes)
}

fn u32_at(bytes: &[u8], i: usize) -> Option<u32> {
    bytes
        .get(i..i.checked_add(4)?)
        .and_then(|b| b.try_into().ok())
        .map(u32::from_le_bytes)
}

/// Walks the top-level records and checks every chunk with [`check_chunk`] before anything
/// allocates for it. Returns the largest uncompressed chunk size seen (0 without chunks).
/// Structural errors are left to the MCAP reader, which names them.
fn check_chunk_sizes(bytes: &[u8]) -> Result<u64, String> {
    let mut largest = 0;
    let mut i = 8; // after the magic
    while let (Some(&op), Some(len)) = (bytes.get(i), u64_at(bytes, i + 1)) {
        let body = i + 9;
        if op == 0x06 {
            largest = largest.max(check_chunk(bytes, i, len)?);
        }
        let Some(next) = usize::try_from(len).ok().and_then(|l| body.checked_add(l)) else {
            break;
        };
        if next > bytes.len() {
            break;
        }
        i = next;
    }
    Ok(largest)
}

/// Checks the chunk record at byte `i` (body `len` bytes) and returns its uncompressed size (0
/// where the file ends before it): it may claim at most [`MAX_CHUNK_BYTES`], or
/// [`MAX_CHUNK_RATIO`] times the compressed bytes actually present, and the records of an
/// uncompressed chunk must fit in it (see [`check_stored_records`]).
fn check_chunk(bytes: &[u8], i: usize, len: u64) -> Result<u64, String> {
    // body: start time, end time, uncompressed size, crc, compression, records length, records
    let body = i + 9;
    let present = u64::try_from(bytes.len().saturating_sub(body)).unwrap_or(u64::MAX);
    let cap = len
        .min(present)
        .saturating_mul(MAX_CHUNK_RATIO)
        .clamp(MIN_CHUNK_CAP_BYTES, MAX_CHUNK_BYTES);
    let Some(size) = u64_at(bytes, body + 16) else {
        return Ok(0);
    };
    if size > cap {
        return Err(format!(
            "chunk at byte {i} claims {size} uncompressed bytes (at most {cap} accepted)"
        ));
    }
    if u32_at(bytes, body + 28) == Some(0)
        && let Some(records_len) = u64_at(bytes, body + 32)
    {
        check_stored_records(bytes, i, body + 40, records_len)?;
    }
    Ok(size)
}

/// The records of an uncompressed chunk (starting at byte `start`, `records_len` bytes) must
/// each end inside the chunk: the mcap crate (0.26) subtracts a record's length from what is
/// left of the chunk without checking, which overflows on a record that runs past it.
fn check_stored_records(
    bytes: &[u8],
    chunk_at: usize,
    start: usize,
    records_len: u64,
) -> Result<(), String> {
    let (mut j, mut left) = (start, records_len);
    while left > 0 {
        // a record the file ends inside is reported by the reader
        let Some(len) = u64_at(bytes, j.saturating_add(1)) else {
            return Ok(());
        };
        let need = len.checked_add(9).filter(|&n| n <= left).ok_or_else(|| {
            format!(
                "chunk at byte {chunk_at}: the record at byte {j} runs past the end of the chunk"
            )
        })?;
        left -= need;
        let Some(next) = usize::try_from(need).ok().and_then(|n| j.checked_add(n)) else {
            return Ok(());
        };
        j = next;
    }
    Ok(())
}

/// Checks that every length-prefixed string of a schema or channel record fits in what is left
/// of the record: mcap 0.26 parses them with binrw, which reserves a string's claimed length (up
/// to 4 GiB from a `u32`) before reading it, so a 10-byte schema record claiming a
/// 3,225,419,776-byte encoding allocated that much (found by the `mcap_log` fuzz target under
/// AddressSanitizer). A record the file ends inside is left to the parser, which names it.
fn check_record_strings(opcode: u8, data: &[u8]) -> Result<(), String> {
    let (what, ids) = match opcode {
        op::SCHEMA => ("schema", 2),   // id u16; name, encoding
        op::CHANNEL => ("channel", 4), // id u16, schema id u16; topic, encoding, metadata
        _ => return Ok(()),
    };
    // the string at byte `i`: its end, or `None` when its length does not fit in the record
    let string_end = |i: usize| -> Result<Option<usize>, String> {
        let Some(len) = u32_at(data, i) else {
            return Ok(None);
        };
        let left = data.len().saturating_sub(i + 4);
        match usize::try_from(len).ok().filter(|&l| l <= left) {
            Some(l) => Ok(Some(i + 4 + l)),
            None => Err(format!(
                "{what} record: a string at byte {i} of the record claims {len} bytes, but only {left} are left"
            )),
        }
    };
    let mut i = ids;
    for _ in 0..2 {
        match string_end(i)? {
            Some(end) => i = end,
            None => return Ok(()),
        }
    }
    if opcode == op::CHANNEL
        && let Some(map_len) = u32_at(data, i)
    {
        // metadata: a byte length, then key and value strings up to it. The reader takes a
        // key *and* its value while it has not reached the map's end, so a key that ends at
        // the end is followed by a value read from past it: check both of every pair (a value
        // claiming 4,284,484,363 bytes there was found by the ASan campaign)
        let start = i + 4;
        let end = usize::try_from(map_len)
            .ok()
            .and_then(|l| start.checked_add(l))
            .map_or(data.len(), |e| e.min(data.len()));
        i = start;
        'pairs: while i < end {
            for _ in 0..2 {
                match string_end(i)? {
                    Some(next) => i = next,
                    None => break 'pairs,
                }
            }
        }
    }
    Ok(())
}

/// Decodes a CDR payload with its 4-byte encapsulation header (big- or little-endian plain CDR).
fn decode<'de, T: Deserialize<'de>>(data: &'de [u8]) -> Result<T, String> {
    let (head, body) = data
        .split_at_checked(4)
        .ok_or("payload shorter than the CDR header")?;
    let r = match head.get(1) {
        Some(0) => cdr_encoding::from_bytes::<T, BigEndian>(body),
        Some(1) => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        _ => return Err(format!("unsupported CDR encapsulation {head:02x?}")),
    };
    r.map(|(v, _)| v).map_err(|e| e.to_string())
}

fn stamp_ns(t: &Time) -> i64 {
    i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec)
}

/// Reads a trajectory from `topic` (or the first Odometry topic, else the first NavSatFix topic).
pub fn read_mcap_trajectory(
    path: &Path,
    topic: Option<&str>,
    origin: Option<GeoOrigin>,
) -> Result<(Trajectory, McapInfo), McapError> {
    let bytes = std::fs::read(path).map_err(|cause| McapError::Io {
        path: path.into(),
        cause,
    })?;
    parse_mcap_trajectory(&bytes, path, topic, origin)
}

/// Reads a trajectory from MCAP bytes; `path` names the source in messages.
pub fn parse_mcap_trajectory(
    bytes: &[u8],
    path: &Path,
    topic: Option<&str>,
    origin: Option<GeoOrigin>,
) -> Result<(Trajectory, McapInfo), McapError> {
    let p = || path.to_path_buf();
    let (topics, messages) =
        scan(bytes, topic).map_err(|message| McapError::Container { path: p(), message })?;
    let (name, kind) =
        choose_topic(&topics, topic).map_err(|message| McapError::Topic { path: p(), message })?;
    let mut stamped: Vec<(i64, Sample)> = Vec::new();
    let mut geo: Vec<(f64, f64, f64)> = Vec::new();
    for (index, (_, _, data)) in messages.iter().filter(|(t, _, _)| *t == name).enumerate() {
        decode_sample(kind, data, &mut stamped, &mut geo).map_err(|message| {
            McapError::Message {
                path: p(),
                topic: name.clone(),
                index,
                message,
            }
        })?;
    }
    let mut used_origin = None;
    if kind == TopicKind::NavSatFix {
        let o = origin.unwrap_or_else(|| {
            let (lat, lon, alt) = geo.first().copied().unwrap_or_default();
            GeoOrigin {
                lat_deg: lat,
                lon_deg: lon,
                alt_m: alt,
            }
        });
        for ((_, s), &(lat, lon, alt)) in stamped.iter_mut().zip(&geo) {
            (s.x, s.y) = o.enu(lat, lon, alt);
        }
        used_origin = Some(o);
    }
    let epoch = Timestamp(stamped.first().map_or(0, |(t, _)| *t));
    let samples: Vec<Sample> = stamped
        .into_iter()
        .map(|(t, s)| Sample {
            t: Timestamp(t).secs_since(epoch),
            ..s
        })
        .collect();
    let n = samples.len();
    let traj = match kind {
        TopicKind::Odometry => Trajectory::new(epoch, samples),
        TopicKind::NavSatFix => Trajectory::from_positions(epoch, samples),
    }
    .map_err(|cause| McapError::Trajectory {
        path: p(),
        topic: name.clone(),
        cause,
    })?;
    Ok((
        traj,
        McapInfo {
            topic: name,
            kind,
            messages: n,
            origin: used_origin,
        },
    ))
}

/// The message type a topic's schema name stands for, if sttrack reads it.
fn kind_of(schema: &str) -> Option<TopicKind> {
    match schema {
        "nav_msgs/msg/Odometry" | "nav_msgs/Odometry" => Some(TopicKind::Odometry),
        "sensor_msgs/msg/NavSatFix" | "sensor_msgs/NavSatFix" => Some(TopicKind::NavSatFix),
        _ => None,
    }
}

/// The topic to read: the one asked for (it must exist and be Odometry or NavSatFix), else the
/// first Odometry topic, else the first NavSatFix topic. `topics` are `(name, schema)`.
fn choose_topic(
    topics: &[(String, String)],
    topic: Option<&str>,
) -> Result<(String, TopicKind), String> {
    let list = || {
        topics
            .iter()
            .map(|(t, s)| format!("{t} ({s})"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match topic {
        Some(t) => {
            let (_, schema) = topics
                .iter()
                .find(|(n, _)| n == t)
                .ok_or_else(|| format!("no topic {t}; topics: {}", list()))?;
            let kind = kind_of(schema).ok_or_else(|| {
                format!(
                    "topic {t} has type {schema}; expected nav_msgs/msg/Odometry or sensor_msgs/msg/NavSatFix"
                )
            })?;
            Ok((t.to_string(), kind))
        }
        None => {
            let pick = |k: TopicKind| topics.iter().find(|(_, s)| kind_of(s) == Some(k));
            let (t, s) = pick(TopicKind::Odometry)
                .or_else(|| pick(TopicKind::NavSatFix))
                .ok_or_else(|| format!("no Odometry or NavSatFix topic; topics: {}", list()))?;
            Ok((t.clone(), kind_of(s).unwrap_or(TopicKind::Odometry)))
        }
    }
}

/// Decodes one CDR message of `kind`: its stamp (ns) and sample into `stamped`; a NavSatFix's
/// latitude, longitude and altitude into `geo` (its position is set later, about the origin).
/// Fixes with a negative status (no fix) are dropped.
fn decode_sample(
    kind: TopicKind,
    data: &[u8],
    stamped: &mut Vec<(i64, Sample)>,
    geo: &mut Vec<(f64, f64, f64)>,
) -> Result<(), String> {
    match kind {
        TopicKind::Odometry => {
            let o: Odometry = decode(data)?;
            let q = &o.pose.pose.orientation;
            let yaw = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
            let pos = &o.pose.pose.position;
            stamped.push((
                stamp_ns(&o.header.stamp),
                Sample::new(0.0, pos.x, pos.y, o.twist.twist.linear.x, yaw),
            ));
        }
        TopicKind::NavSatFix => {
            let f: NavSatFix = decode(data)?;
            if f.status.status >= 0 {
                geo.push((f.latitude, f.longitude, f.altitude));
                stamped.push((
                    stamp_ns(&f.header.stamp),
                    Sample::new(0.0, 0.0, 0.0, 0.0, 0.0),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAGIC: &[u8] = b"\x89MCAP0\r\n";

    fn record(op: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![op];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    }

    fn string(s: &str) -> Vec<u8> {
        let mut r = (s.len() as u32).to_le_bytes().to_vec();
        r.extend_from_slice(s.as_bytes());
        r
    }

    /// A chunk record claiming `uncompressed_size`, holding `records` compressed with `compression`.
    fn chunk(uncompressed_size: u64, compression: &str, records: &[u8]) -> Vec<u8> {
        chunk_claiming(
            uncompressed_size,
            compression,
            records,
            records.len() as u64,
        )
    }

    /// As [`chunk`], with the records' length field set to `records_len`.
    fn chunk_claiming(
        uncompressed_size: u64,
        compression: &str,
        records: &[u8],
        records_len: u64,
    ) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(&0u64.to_le_bytes()); // message start time
        b.extend_from_slice(&0u64.to_le_bytes()); // message end time
        b.extend_from_slice(&uncompressed_size.to_le_bytes());
        b.extend_from_slice(&0u32.to_le_bytes()); // uncompressed crc (0 = not checked)
        b.extend_from_slice(&string(compression));
        b.extend_from_slice(&records_len.to_le_bytes());
        b.extend_from_slice(records);
        record(0x06, &b)
    }

    /// A whole file: magic, header, `chunk`, data end, footer, magic.
    fn file(chunk: &[u8]) -> Vec<u8> {
        let mut f = MAGIC.to_vec();
        f.extend(record(
            0x01,
            &[string("ros2"), string("hand-made")].concat(),
        ));
        f.extend_from_slice(chunk);
        f.extend(record(0x0f, &0u32.to_le_bytes()));
        f.extend(record(0x02, &[0u8; 20]));
        f.extend_from_slice(MAGIC);
        f
    }

    /// One zstd frame holding `content` as a single raw (stored) block.
    fn zstd_raw_frame(content: &[u8]) -> Vec<u8> {
        assert!(content.len() < 256);
        let mut f = 0xFD2F_B528u32.to_le_bytes().to_vec();
        f.push(0x20); // single segment, 1-byte frame content size
        f.push(content.len() as u8);
        let block = 1 | ((content.len() as u32) << 3); // last block, raw
        f.extend_from_slice(&block.to_le_bytes()[..3]);
        f.extend_from_slice(content);
        f
    }

    fn container_error(bytes: &[u8]) -> String {
        match parse_mcap_trajectory(bytes, Path::new("hostile.mcap"), None, None) {
            Err(e @ McapError::Container { .. }) => e.to_string(),
            other => panic!("expected a container error, got {other:?}"),
        }
    }

    #[test]
    fn chunk_claiming_a_terabyte_is_rejected_before_decompressing() {
        let inner = record(0x03, &[0u8; 4]);
        let f = file(&chunk(1 << 40, "zstd", &zstd_raw_frame(&inner)));
        let e = container_error(&f);
        assert!(
            e.starts_with("hostile.mcap: not a readable MCAP file: chunk at byte 8")
                || e.contains("claims 1099511627776 uncompressed bytes"),
            "{e}"
        );
        assert!(e.contains("claims 1099511627776 uncompressed bytes"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }

    #[test]
    fn chunk_beyond_the_compression_ratio_is_rejected() {
        // 13 compressed bytes may expand to at most 1 MiB (the floor), so 2 MiB is refused.
        let f = file(&chunk(2 << 20, "zstd", &zstd_raw_frame(&[0u8; 4])));
        assert!(container_error(&f).contains("claims 2097152 uncompressed bytes"));
    }

    #[test]
    fn record_inside_a_chunk_claiming_an_exabyte_is_an_error_not_an_abort() {
        // The chunk's own size is modest (9 bytes), but the record inside claims 2^62 bytes:
        // without a record length limit the reader would reserve that much before decompressing.
        let mut inner = vec![0x03u8];
        inner.extend_from_slice(&(1u64 << 62).to_le_bytes());
        for compression in ["zstd", ""] {
            let records = if compression.is_empty() {
                inner.clone()
            } else {
                zstd_raw_frame(&inner)
            };
            let f = file(&chunk(inner.len() as u64, compression, &records));
            let e = container_error(&f);
            // stored: caught by the walk over the chunk's records; zstd: by the reader's limit
            let expected = if compression.is_empty() {
                "runs past the end of the chunk"
            } else {
                "4611686018427387904"
            };
            assert!(e.contains(expected), "{compression:?}: {e}");
        }
    }

    #[test]
    fn record_running_past_an_uncompressed_chunk_is_an_error_not_an_overflow() {
        // found by fuzzing: a 14-byte schema record in a chunk whose records are said to be 9
        // bytes made the reader subtract 14 from 9
        let inner = record(0x03, &[0u8; 5]);
        let mut f = file(&chunk_claiming(14, "", &inner, 9));
        assert!(
            container_error(&f)
                .contains("chunk at byte 38: the record at byte 87 runs past the end of the chunk"),
            "{}",
            container_error(&f)
        );
        // 0 < records left < 9: not even the record header fits
        f = file(&chunk_claiming(14, "", &inner, 3));
        assert!(container_error(&f).contains("runs past the end of the chunk"));
    }

    #[test]
    fn strings_longer_than_their_record_are_refused_before_parsing() {
        // a channel (id 1, schema 0, topic "t", encoding "cdr") whose metadata value claims
        // 4 GiB − 1 bytes: binrw would reserve that before reading
        let mut body = vec![1, 0, 0, 0];
        body.extend(string("t"));
        body.extend(string("cdr"));
        let mut map = string("k");
        map.extend_from_slice(&u32::MAX.to_le_bytes());
        body.extend_from_slice(&(map.len() as u32).to_le_bytes());
        body.extend(&map);
        let f = file(&record(0x04, &body));
        let e = container_error(&f);
        // body: 4 bytes of ids, "t" (4 + 1), "cdr" (4 + 3), map length (4), "k" (4 + 1): the
        // value's length at byte 25, nothing after it
        assert!(
            e.ends_with("channel record: a string at byte 25 of the record claims 4294967295 bytes, but only 0 are left"),
            "{e}"
        );
        assert!(
            check_record_strings(op::CHANNEL, &body[..25]).is_ok(),
            "a cut record is the parser's"
        );
    }

    #[test]
    fn hand_made_frame_decodes_when_it_is_honest() {
        // The same builders with a truthful chunk give the ordinary "no topic" answer, so the
        // errors above come from the sizes and not from a malformed frame.
        let inner = record(0x03, &[1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        let f = file(&chunk(inner.len() as u64, "zstd", &zstd_raw_frame(&inner)));
        let e = parse_mcap_trajectory(&f, Path::new("ok.mcap"), None, None).unwrap_err();
        assert!(
            matches!(e, McapError::Topic { .. }),
            "expected no usable topic, got {e}"
        );
    }
}
