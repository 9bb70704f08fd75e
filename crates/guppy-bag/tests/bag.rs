//! The MCAP reader (guppy_bag) on files written here the way rosbag2 and `guppy sim
//! --record` write them: each compression, both CDR byte orders, and files that are damaged,
//! undecodable or hostile.

use std::collections::BTreeMap;
use std::io::Cursor;

use byteorder::BigEndian;
use guppy_bag::write::cdr;
use guppy_bag::{BagError, parse_recording};
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::geometry_msgs::{PoseStamped, Twist, WrenchStamped};
use guppy_msgs::nav_msgs::Odometry;
use guppy_msgs::std_msgs::Float32;
use nalgebra::{UnitQuaternion, Vector3, Vector6};

struct Topic {
    name: &'static str,
    schema: &'static str,
    encoding: &'static str,
}

const TOPICS: [Topic; 6] = [
    Topic {
        name: "/odometry/filtered",
        schema: "nav_msgs/msg/Odometry",
        encoding: "cdr",
    },
    Topic {
        name: "/sim/motor_forces/m_0",
        schema: "std_msgs/msg/Float32",
        encoding: "cdr",
    },
    Topic {
        name: "/cmd_vel",
        schema: "geometry_msgs/msg/Twist",
        encoding: "cdr",
    },
    Topic {
        name: "/control_chassis/wrench_achieved",
        schema: "geometry_msgs/msg/WrenchStamped",
        encoding: "cdr",
    },
    Topic {
        name: "/control_chassis/hold_target",
        schema: "geometry_msgs/msg/PoseStamped",
        encoding: "cdr",
    },
    Topic {
        name: "/rosout",
        schema: "rcl_interfaces/msg/Log",
        encoding: "cdr",
    },
];

fn odometry(i: u32) -> Odometry {
    Odometry::from_state(
        Time::from_nanos(i64::from(i) * 20_000_000),
        &Vector3::new(f64::from(i), 2.0, -1.0),
        &UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1 * f64::from(i)),
        &Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, f64::from(i) * 0.01),
    )
}

/// A file of `n` rounds of one message per topic, then one Float32 payload cut short.
fn file(compression: Option<mcap::Compression>, chunked: bool, n: u32) -> Vec<u8> {
    let options = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(compression)
        .use_chunks(chunked)
        .compression_threads(0);
    let mut buffer = Cursor::new(Vec::new());
    {
        let mut writer = options.create(&mut buffer).expect("writer");
        let mut ids = Vec::new();
        for topic in &TOPICS {
            let schema = writer
                .add_schema(topic.schema, "ros2msg", b"")
                .expect("schema");
            ids.push(
                writer
                    .add_channel(schema, topic.name, topic.encoding, &BTreeMap::new())
                    .expect("channel"),
            );
        }
        for i in 0..n {
            let t = u64::from(i) * 20_000_000;
            let payloads = [
                cdr(&odometry(i)).expect("cdr"),
                cdr(&Float32 {
                    data: i as f32 * 0.5,
                })
                .expect("cdr"),
                cdr(&Twist::default()).expect("cdr"),
                cdr(&WrenchStamped::default()).expect("cdr"),
                cdr(&PoseStamped::default()).expect("cdr"),
                vec![0, 1, 0, 0, 1, 2, 3],
            ];
            for (id, data) in ids.iter().zip(payloads) {
                let header = mcap::records::MessageHeader {
                    channel_id: *id,
                    sequence: i,
                    log_time: t,
                    publish_time: t,
                };
                writer.write_to_known_channel(&header, &data).expect("msg");
            }
        }
        let header = mcap::records::MessageHeader {
            channel_id: ids[1],
            sequence: n,
            log_time: u64::from(n) * 20_000_000,
            publish_time: 0,
        };
        writer
            .write_to_known_channel(&header, &[0, 1, 0, 0, 1])
            .expect("msg");
        writer.finish().expect("finish");
    }
    buffer.into_inner()
}

#[test]
fn every_compression_decodes_every_type_and_names_the_rest() {
    let cases = [
        (None, false),
        (None, true),
        (Some(mcap::Compression::Zstd), true),
        (Some(mcap::Compression::Lz4), true),
    ];
    for (compression, chunked) in cases {
        let bytes = file(compression, chunked, 50);
        let recording = parse_recording(&bytes, "t.mcap").expect("reads");
        let what = format!("{compression:?} chunked {chunked}");
        assert_eq!(recording.damage, None, "{what}");
        let odometry = recording.odometry("/odometry/filtered");
        assert_eq!(odometry.len(), 50, "{what}");
        assert_eq!(odometry[7].message, self::odometry(7), "{what}");
        assert_eq!(odometry[7].log_time_ns, 140_000_000);
        let forces = recording.float32("/sim/motor_forces/m_0");
        assert_eq!(forces.len(), 50);
        assert_eq!(forces[9].message.data, 4.5);
        assert_eq!(recording.twist("/cmd_vel").len(), 50);
        assert_eq!(
            recording
                .wrench_stamped("/control_chassis/wrench_achieved")
                .len(),
            50
        );
        assert_eq!(
            recording.pose_stamped("/control_chassis/hold_target").len(),
            50
        );
        assert_eq!(recording.decoded, 250);
        let rosout = &recording.skipped["/rosout"];
        assert_eq!(rosout.count, 50);
        assert_eq!(rosout.type_name, "rcl_interfaces/msg/Log");
        let cut = &recording.skipped["/sim/motor_forces/m_0"];
        assert_eq!(cut.count, 1);
        assert!(cut.reason.starts_with("CDR"), "{}", cut.reason);
        assert_eq!(recording.skipped_lines().len(), 2);
    }
}

#[test]
fn big_endian_cdr_decodes() {
    let mut bytes = vec![0, 0, 0, 0];
    cdr_encoding::to_writer::<_, BigEndian, _>(&mut bytes, &odometry(3)).expect("encodes");
    let decoded: Odometry = guppy_bag::cdr_body(&bytes).expect("decodes");
    assert_eq!(decoded, odometry(3));
    let error = guppy_bag::cdr_body::<Odometry>(&[0, 2, 0, 0, 1]).expect_err("XCDR2");
    assert!(error.contains("not plain CDR"), "{error}");
}

#[test]
fn a_cut_recording_keeps_what_came_before() {
    let bytes = file(None, false, 100);
    let cut = &bytes[..bytes.len() / 2];
    let recording = parse_recording(cut, "cut.mcap").expect("keeps the first half");
    assert!(recording.damage.is_some());
    let n = recording.odometry("/odometry/filtered").len();
    assert!((40..=60).contains(&n), "{n}");
    // Chunked and compressed: whole chunks before the cut survive.
    let bytes = file(Some(mcap::Compression::Zstd), true, 3000);
    let cut = &bytes[..bytes.len() * 3 / 4];
    let recording = parse_recording(cut, "cut.mcap").expect("keeps the chunks");
    assert!(recording.damage.is_some());
    assert!(!recording.odometry("/odometry/filtered").is_empty());
}

#[test]
fn not_mcap_is_a_clear_error() {
    for bytes in [
        &b""[..],
        b"hello world, not an mcap file",
        &[0x89, b'M', b'C', b'A', b'P'],
    ] {
        match parse_recording(bytes, "x.mcap") {
            Err(BagError::Mcap { source_name, .. }) => assert_eq!(source_name, "x.mcap"),
            other => panic!("{other:?}"),
        }
    }
    let error = guppy_bag::read_recording("/nonexistent/r.mcap").expect_err("no file");
    assert!(error.to_string().contains("/nonexistent/r.mcap"), "{error}");
}

#[test]
fn a_huge_declared_record_is_refused_without_allocating_it() {
    // Magic, then a record (opcode 0x01, header) declaring 2^62 bytes.
    let mut bytes = b"\x89MCAP0\r\n".to_vec();
    bytes.push(0x01);
    bytes.extend_from_slice(&(1u64 << 62).to_le_bytes());
    bytes.extend_from_slice(&[0; 64]);
    let error = parse_recording(&bytes, "huge.mcap").expect_err("refused");
    assert!(matches!(error, BagError::Mcap { .. }), "{error}");
}

#[test]
fn a_chunk_whose_record_overruns_it_is_damage_not_a_panic() {
    // An uncompressed chunk holding a record that declares more bytes than the chunk has (the
    // fuzzer's find: the mcap crate's own chunk walk overflowed on it).
    let good = file(None, true, 5);
    let recording = parse_recording(&good, "good.mcap").expect("reads");
    assert_eq!(recording.odometry("/odometry/filtered").len(), 5);
    // The first chunk record: opcode 0x06 after the header record.
    let start = good
        .windows(1)
        .enumerate()
        .skip(8)
        .find(|(i, w)| w[0] == 0x06 && good[i + 9 + 24 + 4..].starts_with(&[0, 0, 0, 0]))
        .map(|(i, _)| i)
        .expect("a chunk");
    // The chunk's body: 8 + 8 + 8 + 4 + 4 (empty compression) + 8, then its records; make the
    // first inner record's length huge.
    let inner = start + 9 + 40;
    let mut bad = good.clone();
    bad[inner + 1..inner + 9].copy_from_slice(&(1u64 << 40).to_le_bytes());
    // Its CRC would give it away first: 0 means none.
    bad[start + 9 + 24..start + 9 + 28].copy_from_slice(&[0; 4]);
    match parse_recording(&bad, "bad.mcap") {
        Err(BagError::Mcap { message, .. }) => assert!(message.contains("declares"), "{message}"),
        Ok(recording) => assert!(recording.damage.is_some()),
        Err(other) => panic!("{other}"),
    }
    // A chunk declaring more than the cap uncompressed.
    let mut bad = good.clone();
    bad[start + 9 + 16..start + 9 + 24].copy_from_slice(&(1u64 << 40).to_le_bytes());
    match parse_recording(&bad, "bad.mcap") {
        Err(BagError::Mcap { message, .. }) => {
            assert!(message.contains("uncompressed"), "{message}")
        }
        Ok(recording) => assert!(recording.damage.is_some()),
        Err(other) => panic!("{other}"),
    }
}
