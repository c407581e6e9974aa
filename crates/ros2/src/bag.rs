//! rosbag2 logs: the joint states of a bag — one `.mcap` file (ROS 2's default storage since
//! Jazzy) or `.db3` file (sqlite3, Humble's), or a bag folder (`metadata.yaml` beside its
//! storage files) — with their header stamps, for `fit` and `predict`.

use std::path::{Path, PathBuf};

use crate::msgs::JointState;

/// A joint state of a bag and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Stamped {
    /// The message's header stamp, s.
    pub stamp: f64,
    /// The message.
    pub state: JointState,
}

/// What can be wrong with a bag.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BagError {
    /// The file or folder cannot be read.
    #[error("{path}: {cause}")]
    Io {
        /// The path.
        path: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// The storage is not one we read.
    #[error("{path}: {message}")]
    Storage {
        /// The path.
        path: PathBuf,
        /// What it is.
        message: String,
    },
    /// A record or message does not decode.
    #[error("{path}: message {index} on {topic}: {message}")]
    Message {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Its index on the topic.
        index: usize,
        /// Why.
        message: String,
    },
    /// The topic is not in the bag, or not a JointState.
    #[error("{path}: {message}")]
    Topic {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// The storage files of `path`: itself if a file, else the bag folder's `.mcap` (and `.db3`)
/// files in name order.
fn storage_files(path: &Path) -> Result<Vec<PathBuf>, BagError> {
    let io = |cause| BagError::Io { path: path.to_path_buf(), cause };
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("mcap" | "db3")))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(BagError::Storage {
            path: path.to_path_buf(),
            message: "no .mcap or .db3 storage file in the bag folder".into(),
        });
    }
    Ok(files)
}

/// The largest chunk, uncompressed, a bag may hold (rosbag2 writes chunks of about 1 MiB).
pub const MAX_CHUNK: u64 = 256 << 20;

/// A chunk's records, decompressed here, bounded: exactly its stated uncompressed size or an
/// error. (mcap 0.24's own streaming reader spins for ever on a chunk whose compressed data
/// end early, and reserves whatever length a record inside a chunk claims — both found by the
/// `ros2_bag` fuzz target — so we walk the records ourselves and use its parsers only on
/// bounded buffers.)
fn chunk_records(header: &mcap::records::ChunkHeader, data: &[u8]) -> Result<Vec<u8>, String> {
    use std::io::Read as _;
    let (want, got) = (header.uncompressed_size, data.len() as u64);
    if got != header.compressed_size || want > MAX_CHUNK {
        return Err(format!(
            "a chunk states {} compressed bytes ({got} present) and {want} uncompressed (at \
             most {MAX_CHUNK})",
            header.compressed_size
        ));
    }
    let mut out = Vec::new();
    let read = match header.compression.as_str() {
        "" => {
            out.extend_from_slice(data);
            Ok(got)
        }
        "zstd" => zstd::stream::read::Decoder::new(data)
            .and_then(|d| d.take(want + 1).read_to_end(&mut out).map(|n| n as u64)),
        "lz4" => lz4::Decoder::new(data)
            .and_then(|d| d.take(want + 1).read_to_end(&mut out).map(|n| n as u64)),
        other => return Err(format!("a chunk compressed by '{other}', not zstd or lz4")),
    };
    match read {
        Ok(n) if n == want => Ok(out),
        _ => Err(format!("a chunk's data do not decompress to its {want} stated bytes")),
    }
}

/// Appends the JointStates on `topic` of the MCAP bytes of `file` (named in errors) to `out`:
/// every record in file order, chunks decompressed to exactly their stated size (at most
/// [`MAX_CHUNK`]), channels matched to their topic and schema as they are declared.
///
/// # Errors
/// Bytes that are not MCAP, the topic carrying another type, a message that does not decode.
pub fn mcap_states(
    bytes: &[u8],
    file: &Path,
    topic: &str,
    out: &mut Vec<Stamped>,
) -> Result<(), BagError> {
    use mcap::records::Record;
    let storage = |message: String| BagError::Storage {
        path: file.to_path_buf(),
        message: format!("not a readable MCAP file: {message}"),
    };
    let mut schemas: std::collections::HashMap<u16, String> = Default::default();
    // Channel id → whether it is `topic` (checked to carry JointState when declared).
    let mut channels: std::collections::HashMap<u16, bool> = Default::default();
    let mut index = 0;
    let mut take = |r: Record<'_>, index: &mut usize| -> Result<(), BagError> {
        match r {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let ours = c.topic == topic;
                let ty = schemas.get(&c.schema_id).map_or("", String::as_str);
                if ours && ty != "sensor_msgs/msg/JointState" {
                    return Err(BagError::Topic {
                        path: file.to_path_buf(),
                        message: format!("{topic} carries '{ty}', not sensor_msgs/msg/JointState"),
                    });
                }
                channels.insert(c.id, ours);
            }
            Record::Message { header, data } if channels.get(&header.channel_id) == Some(&true) => {
                let state = decode(&data).map_err(|message| BagError::Message {
                    path: file.to_path_buf(),
                    topic: topic.into(),
                    index: *index,
                    message,
                })?;
                out.push(Stamped { stamp: state.header.stamp.as_secs_f64(), state });
                *index += 1;
            }
            _ => {}
        }
        Ok(())
    };
    let top = mcap::read::LinearReader::new(bytes).map_err(|e| storage(e.to_string()))?;
    for record in top {
        match record.map_err(|e| storage(e.to_string()))? {
            Record::Chunk { header, data } => {
                let inner = chunk_records(&header, &data).map_err(storage)?;
                for r in mcap::read::LinearReader::sans_magic(&inner) {
                    take(r.map_err(|e| storage(e.to_string()))?, &mut index)?;
                }
            }
            r => take(r, &mut index)?,
        }
    }
    Ok(())
}

/// Serializes a `JointState` as a bag stores it: the CDR little-endian encapsulation header,
/// then CDR (what [`decode`] reads).
///
/// # Errors
/// The serializer's (a message too large for CDR's 32-bit lengths).
pub fn encode(state: &JointState) -> Result<Vec<u8>, String> {
    let body = rustdds::cdr_encoding::to_vec::<JointState, byteorder::LittleEndian>(state)
        .map_err(|e| e.to_string())?;
    let mut out = vec![0, 1, 0, 0];
    out.extend_from_slice(&body);
    Ok(out)
}

/// An MCAP file of `states` on `topic` as rosbag2 writes one (schema
/// `sensor_msgs/msg/JointState`, `cdr` messages, log time from the header stamps): the writer
/// of the tests and the fuzz targets' seeds.
///
/// # Errors
/// The MCAP writer's, or a message's serializer's.
pub fn to_mcap(states: &[JointState], topic: &str) -> Result<Vec<u8>, String> {
    let mut buf = std::io::Cursor::new(Vec::new());
    let e = |e: mcap::McapError| e.to_string();
    {
        let mut w = mcap::Writer::new(&mut buf).map_err(e)?;
        let schema = w.add_schema("sensor_msgs/msg/JointState", "ros2msg", b"").map_err(e)?;
        let channel =
            w.add_channel(schema, topic, "cdr", &std::collections::BTreeMap::new()).map_err(e)?;
        for (k, m) in states.iter().enumerate() {
            let t = (m.header.stamp.as_secs_f64() * 1e9) as u64;
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: k as u32,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&header, &encode(m)?).map_err(e)?;
        }
        w.finish().map_err(e)?;
    }
    Ok(buf.into_inner())
}

/// Decodes one serialized ROS 2 `JointState` as a bag stores it: the 4-byte encapsulation
/// header (CDR, little or big endian), then CDR.
///
/// # Errors
/// Fewer than 4 bytes, another encapsulation, CDR that is not a `JointState`.
pub fn decode(data: &[u8]) -> Result<JointState, String> {
    if data.len() < 4 {
        return Err(format!("{} bytes: shorter than the CDR header", data.len()));
    }
    let body = &data[4..];
    let r = match data[1] {
        1 => rustdds::cdr_encoding::from_bytes::<JointState, byteorder::LittleEndian>(body),
        0 => rustdds::cdr_encoding::from_bytes::<JointState, byteorder::BigEndian>(body),
        k => return Err(format!("encapsulation kind {k} is not plain CDR")),
    };
    r.map(|(m, _)| m).map_err(|e| format!("{e}"))
}

/// Appends the JointStates on `topic` of a sqlite3 storage file (Humble's default) to `out`, in
/// their time order.
fn sqlite_states(file: &Path, topic: &str, out: &mut Vec<Stamped>) -> Result<(), BagError> {
    let storage = |e: rusqlite::Error| BagError::Storage {
        path: file.to_path_buf(),
        message: format!("not a readable rosbag2 sqlite3 file: {e}"),
    };
    let db =
        rusqlite::Connection::open_with_flags(file, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
            .map_err(storage)?;
    let ty: Option<String> = db
        .query_row("SELECT type FROM topics WHERE name = ?1", [topic], |r| r.get(0))
        .map(Some)
        .or_else(|e| if e == rusqlite::Error::QueryReturnedNoRows { Ok(None) } else { Err(e) })
        .map_err(storage)?;
    match ty.as_deref() {
        None => return Ok(()),
        Some("sensor_msgs/msg/JointState") => {}
        Some(other) => {
            return Err(BagError::Topic {
                path: file.to_path_buf(),
                message: format!("{topic} carries '{other}', not sensor_msgs/msg/JointState"),
            })
        }
    }
    let mut q = db
        .prepare(
            "SELECT m.data FROM messages m JOIN topics t ON m.topic_id = t.id \
             WHERE t.name = ?1 ORDER BY m.timestamp, m.id",
        )
        .map_err(storage)?;
    let rows = q.query_map([topic], |r| r.get::<_, Vec<u8>>(0)).map_err(storage)?;
    for (index, data) in rows.enumerate() {
        let data = data.map_err(storage)?;
        let state = decode(&data).map_err(|message| BagError::Message {
            path: file.to_path_buf(),
            topic: topic.into(),
            index,
            message,
        })?;
        out.push(Stamped { stamp: state.header.stamp.as_secs_f64(), state });
    }
    Ok(())
}

/// The JointState messages on `topic` of the bag at `path`, in their order in the files.
///
/// # Errors
/// A path that cannot be read, a storage we do not read, a topic that is not
/// there or not `sensor_msgs/msg/JointState`, a message that does not decode (named with its
/// file and index).
pub fn joint_states(path: &Path, topic: &str) -> Result<Vec<Stamped>, BagError> {
    let mut out = Vec::new();
    let mut found = false;
    for file in storage_files(path)? {
        if file.extension().and_then(|e| e.to_str()) == Some("db3") {
            let before = out.len();
            sqlite_states(&file, topic, &mut out)?;
            found |= out.len() > before;
            continue;
        }
        let bytes =
            std::fs::read(&file).map_err(|cause| BagError::Io { path: file.clone(), cause })?;
        let before = out.len();
        mcap_states(&bytes, &file, topic, &mut out)?;
        found |= out.len() > before;
    }
    if !found {
        return Err(BagError::Topic {
            path: path.to_path_buf(),
            message: format!("no messages on {topic}"),
        });
    }
    Ok(out)
}

/// Splits a stream at its gaps: a step longer than `factor` × the median step (or not
/// forward in time) starts a new segment. Each message's segment index, from 0 (the rule
/// `fit` applies to a log's time column, [`neuromotor_invdyn::log::time_runs`]).
pub fn segments(stamps: &[f64], factor: f64) -> Vec<usize> {
    neuromotor_invdyn::log::time_runs(stamps, factor)
}

/// The joint states as a log `fit` reads: a header `t,segment,q_<joint>…,qd_<joint>…,
/// tau_<joint>…` in `joints`' order (matched by name; other joints left out), a row per
/// message, full precision; `segment` numbers the runs between gaps ([`segments`], steps over
/// `gap_factor` × the median), so that derivatives are never taken across one.
///
/// # Errors
/// A message that lacks one of `joints`, has mismatched lengths, NaN, or no effort (the
/// targets), named with its index.
pub fn to_log_csv(
    states: &[Stamped],
    joints: &[String],
    gap_factor: f64,
) -> Result<String, String> {
    let mut map = crate::joints::JointMap::new(joints.to_vec());
    let mut s = crate::joints::ArmState::zeros(joints.len());
    let seg = segments(&states.iter().map(|m| m.stamp).collect::<Vec<_>>(), gap_factor);
    let mut out = String::from("t,segment");
    for p in ["q", "qd", "tau"] {
        for j in joints {
            out.push_str(&format!(",{p}_{j}"));
        }
    }
    out.push('\n');
    for (i, m) in states.iter().enumerate() {
        map.read(&m.state, &mut s).map_err(|e| format!("message {i}: {e}"))?;
        let tau = s
            .effort
            .as_ref()
            .ok_or_else(|| format!("message {i}: no effort (the torques to fit)"))?;
        out.push_str(&format!("{:?},{}", m.stamp, seg[i]));
        for v in s.q.iter().chain(&s.qd).chain(tau) {
            out.push_str(&format!(",{v:?}"));
        }
        out.push('\n');
    }
    Ok(out)
}
