//! ROS 2 MCAP logs: trajectories from `nav_msgs/msg/Odometry` and `sensor_msgs/msg/NavSatFix`
//! messages (CDR-encoded).
//!
//! - **Odometry**: time = header stamp (integer nanoseconds), position = `pose.pose.position`
//!   (x east, y north in the odometry frame, expected ENU), heading = yaw of
//!   `pose.pose.orientation`, speed = `twist.twist.linear.x` (forward speed in the child frame).
//! - **NavSatFix**: latitude/longitude converted to local ENU (WGS-84) about the given origin or the
//!   first fix; speed and heading derived from the positions. Fixes with status −1 (no fix) are skipped.

use byteorder::{BigEndian, LittleEndian};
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
    let container = |e: mcap::McapError| McapError::Container {
        path: p(),
        message: e.to_string(),
    };
    // topics and their schemas, in order of first appearance
    let mut topics: Vec<(String, String)> = Vec::new();
    let mut messages: Vec<(String, i64, Vec<u8>)> = Vec::new();
    for m in mcap::MessageStream::new(bytes).map_err(container)? {
        let m = m.map_err(container)?;
        let schema = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        if !topics.iter().any(|(t, _)| *t == m.channel.topic) {
            topics.push((m.channel.topic.clone(), schema));
        }
        if topic.is_none_or(|t| t == m.channel.topic) {
            #[allow(clippy::cast_possible_wrap)]
            messages.push((
                m.channel.topic.clone(),
                m.log_time as i64,
                m.data.into_owned(),
            ));
        }
    }
    let kind_of = |schema: &str| match schema {
        "nav_msgs/msg/Odometry" | "nav_msgs/Odometry" => Some(TopicKind::Odometry),
        "sensor_msgs/msg/NavSatFix" | "sensor_msgs/NavSatFix" => Some(TopicKind::NavSatFix),
        _ => None,
    };
    let list = || {
        topics
            .iter()
            .map(|(t, s)| format!("{t} ({s})"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (name, kind) = match topic {
        Some(t) => {
            let (_, schema) =
                topics
                    .iter()
                    .find(|(n, _)| n == t)
                    .ok_or_else(|| McapError::Topic {
                        path: p(),
                        message: format!("no topic {t}; topics: {}", list()),
                    })?;
            let kind = kind_of(schema).ok_or_else(|| McapError::Topic {
                path: p(),
                message: format!(
                    "topic {t} has type {schema}; expected nav_msgs/msg/Odometry or sensor_msgs/msg/NavSatFix"
                ),
            })?;
            (t.to_string(), kind)
        }
        None => {
            let pick = |k: TopicKind| topics.iter().find(|(_, s)| kind_of(s) == Some(k));
            let (t, s) = pick(TopicKind::Odometry)
                .or_else(|| pick(TopicKind::NavSatFix))
                .ok_or_else(|| McapError::Topic {
                    path: p(),
                    message: format!("no Odometry or NavSatFix topic; topics: {}", list()),
                })?;
            (t.clone(), kind_of(s).unwrap_or(TopicKind::Odometry))
        }
    };
    let mut stamped: Vec<(i64, Sample)> = Vec::new();
    let mut geo: Vec<(f64, f64, f64)> = Vec::new();
    let bad = |index: usize, message: String| McapError::Message {
        path: p(),
        topic: name.clone(),
        index,
        message,
    };
    for (index, (_, _, data)) in messages.iter().filter(|(t, _, _)| *t == name).enumerate() {
        match kind {
            TopicKind::Odometry => {
                let o: Odometry = decode(data).map_err(|m| bad(index, m))?;
                let q = &o.pose.pose.orientation;
                let yaw =
                    (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
                let pos = &o.pose.pose.position;
                stamped.push((
                    stamp_ns(&o.header.stamp),
                    Sample::new(0.0, pos.x, pos.y, o.twist.twist.linear.x, yaw),
                ));
            }
            TopicKind::NavSatFix => {
                let f: NavSatFix = decode(data).map_err(|m| bad(index, m))?;
                if f.status.status < 0 {
                    continue;
                }
                geo.push((f.latitude, f.longitude, f.altitude));
                stamped.push((
                    stamp_ns(&f.header.stamp),
                    Sample::new(0.0, 0.0, 0.0, 0.0, 0.0),
                ));
            }
        }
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
            let (e, n, _) = map_3d::geodetic2enu(
                lat.to_radians(),
                lon.to_radians(),
                alt,
                o.lat_deg.to_radians(),
                o.lon_deg.to_radians(),
                o.alt_m,
                map_3d::Ellipsoid::WGS84,
            );
            s.x = e;
            s.y = n;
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
