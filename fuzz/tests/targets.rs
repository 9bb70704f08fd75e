//! One fuzz target per parser of outside input, each for the time budget of
//! `guppy_fuzz::fuzz` (see the crate docs for running them longer).

use byteorder::{BigEndian, LittleEndian};
use guppy_can::codec::{
    EstopPolarity, decode_board_message, decode_board_state, decode_estop, decode_heartbeat,
    decode_throttle,
};
use guppy_can::{CanFrame, StandardId};
use guppy_config::lines::{Lines, MAX_LINE_BYTES, parse_numbers};
use guppy_config::{DEFAULT_NODE_NAME, parse_params_str};
use guppy_control::allocation::Allocator;
use guppy_fuzz::fuzz;
use guppy_msgs::geometry_msgs::Twist;
use guppy_msgs::guppy_msgs::{SetHoldPoseRequest, State};
use guppy_msgs::nav_msgs::Odometry;
use nalgebra::Vector6;
use serde::Serialize;
use serde::de::DeserializeOwned;

const PARAMS_FILES: [&str; 3] = [
    include_str!("../../config/guppy.yaml"),
    include_str!("../../config/bluerov2_heavy.yaml"),
    include_str!("../../crates/guppy-config/tests/data/guppy_original_layout.yaml"),
];

/// Params YAML text -> validated parameters -> an allocator and a controller that deliver
/// finite thrust.
#[test]
fn params_reader() {
    let mut seeds: Vec<Vec<u8>> = PARAMS_FILES.iter().map(|t| t.as_bytes().to_vec()).collect();
    seeds.push(b"a: &a [1, 2]\nb: *a\ncontrol_chassis:\n  ros__parameters:\n    x: *a\n".to_vec());
    seeds.push(include_bytes!("../../config/sim/guppy.yaml").to_vec());
    fuzz("params_reader", &seeds, |bytes| {
        let text = String::from_utf8_lossy(bytes);
        let _ = guppy_sim::parse_sim_str(&text, "fuzz.yaml");
        let Ok(loaded) = parse_params_str(&text, DEFAULT_NODE_NAME, "fuzz.yaml") else {
            return false;
        };
        let mut allocator = Allocator::from_params(&loaded.params).expect("valid params allocate");
        let wrench = Vector6::new(10.0, -5.0, 30.0, 1.0, -1.0, 2.0);
        let allocation = allocator.solve(&wrench);
        assert!(
            allocation.thrust().iter().all(|t| t.is_finite()),
            "non-finite thrust {:?}",
            allocation.thrust()
        );
        controller_ticks(&loaded.params);
        true
    });
}

/// Ten ticks of a controller built from `params`, moving and holding: thrust and throttle
/// stay finite.
fn controller_ticks(params: &guppy_control::params::ChassisControllerParams) {
    use guppy_control::controller::{ChassisController, Inputs, Odometry};
    let mut controller = ChassisController::new(params).expect("valid params build");
    for tick in 0..10 {
        let inputs = Inputs {
            command: Vector6::new(0.3 * f64::from(tick % 2), 0.0, -0.1, 0.0, 0.0, 0.2),
            odometry: Odometry {
                position: nalgebra::Vector3::new(0.1, -0.2, -1.0),
                orientation: nalgebra::Quaternion::new(0.99, 0.0, 0.1, 0.05),
                twist: Vector6::new(0.2, 0.0, 0.0, 0.0, 0.1, 0.0),
            },
            enabled: true,
            hold_command: None,
        };
        let outputs = controller.tick(&inputs, 0.001);
        assert!(
            outputs
                .thrust()
                .iter()
                .chain(outputs.throttle())
                .all(|v| v.is_finite()),
            "non-finite output {:?}",
            outputs.thrust()
        );
    }
}

/// Simulated-vehicle files -> a simulator that runs 0.2 s with every thruster driven: no panic
/// (a latency of 1e300 s once overflowed the odometry clock).
#[test]
fn sim_model() {
    let seeds = vec![
        include_bytes!("../../config/sim/guppy.yaml").to_vec(),
        include_bytes!("../../config/sim/bluerov2_heavy.yaml").to_vec(),
    ];
    fuzz("sim_model", &seeds, |bytes| {
        let text = String::from_utf8_lossy(bytes);
        let Ok(loaded) = guppy_sim::parse_sim_str(&text, "fuzz.yaml") else {
            return false;
        };
        let Ok(mut sim) = guppy_sim::Simulator::new(&loaded.config) else {
            return false;
        };
        let throttles = vec![0.5; sim.motor_count()];
        let steps = (0.2 / sim.dt_s()).round() as usize;
        for _ in 0..steps {
            if sim.send_throttles(&throttles).is_err() || sim.step().is_err() {
                break;
            }
            while sim.pop_odometry().is_some() {}
        }
        true
    });
}

/// Input lines (alloc wrenches, replay, open-loop rows): the reader and the number parser.
#[test]
fn input_lines() {
    let seeds = vec![
        b"# Fx Fy Fz Tx Ty Tz\n\n10 0 0 0 0 0\n0,0,-45, 0,0,0\n".to_vec(),
        b"t,f0,f1\n0,1,2\n0.5, 3 ,4\r\n".to_vec(),
        b"{\"t\": 0.0, \"cmd_vel\": [0,0,0,0,0,0]}\n".to_vec(),
    ];
    fuzz("input_lines", &seeds, |bytes| {
        let mut numbers = false;
        for item in Lines::new(bytes) {
            let Ok((line, text)) = item else { break };
            assert!(text.len() <= MAX_LINE_BYTES);
            assert!(!text.contains('\n'));
            if let Ok(values) = parse_numbers(&text, line) {
                assert!(values.iter().all(|v| v.is_finite()), "{values:?}");
                numbers = true;
            }
        }
        numbers
    });
}

/// CAN frames from the bus: any id, any data length, every decoder.
#[test]
fn can_decoders() {
    let seeds = vec![
        vec![0x04, 0x11, 0, 0, 0x80, 0x3f],
        vec![0x02, 0x01, 5, 0, 0, 0],
        vec![0x00, 0x10, 0xe8, 0x03, 0, 0],
        vec![0x00, 0x20, 1],
    ];
    fuzz("can_decoders", &seeds, |bytes| {
        let [high, low, data @ ..] = bytes else {
            return false;
        };
        let raw = u16::from_be_bytes([*high, *low]);
        let Some(id) = StandardId::new(raw) else {
            return false;
        };
        let Ok(frame) = CanFrame::new(id, data) else {
            assert!(data.len() > 8, "{} data bytes refused", data.len());
            return false;
        };
        let _ = decode_throttle(&frame);
        let _ = decode_board_state(&frame);
        let _ = decode_heartbeat(&frame);
        for polarity in [EstopPolarity::NonZeroEngaged, EstopPolarity::ZeroEngaged] {
            let _ = decode_estop(&frame, polarity);
            let _ = decode_board_message(&frame, polarity);
        }
        decode_throttle(&frame).is_ok()
    });
}

fn cdr_seeds<T: Serialize>(value: &T) -> Vec<Vec<u8>> {
    vec![
        cdr_encoding::to_vec::<T, LittleEndian>(value).expect("serialises"),
        cdr_encoding::to_vec::<T, BigEndian>(value).expect("serialises"),
    ]
}

fn decode_both<T: DeserializeOwned>(bytes: &[u8]) -> Vec<T> {
    let little = cdr_encoding::from_bytes::<T, LittleEndian>(bytes).ok();
    let big = cdr_encoding::from_bytes::<T, BigEndian>(bytes).ok();
    little
        .into_iter()
        .chain(big)
        .map(|(value, _)| value)
        .collect()
}

/// CDR payloads of every type the node subscribes to or serves.
#[test]
fn cdr_messages() {
    let mut odometry = Odometry::default();
    odometry.header.frame_id = "odom".to_owned();
    odometry.child_frame_id = "base_link".to_owned();
    odometry.pose.pose.orientation.w = 1.0;
    let twist = Twist::from(&Vector6::new(0.1, 0.0, -0.2, 0.0, 0.0, 0.3));
    let mut request = SetHoldPoseRequest {
        r#type: SetHoldPoseRequest::GLOBAL,
        ..Default::default()
    };
    request.pose.orientation.w = 1.0;
    let mut seeds = cdr_seeds(&odometry);
    seeds.extend(cdr_seeds(&twist));
    seeds.extend(cdr_seeds(&State {
        state: State::HOLDING,
    }));
    seeds.extend(cdr_seeds(&request));
    fuzz("cdr_messages", &seeds, |bytes| {
        let odometries = decode_both::<Odometry>(bytes);
        for odometry in &odometries {
            let _ = odometry.header.stamp.as_nanos();
            let _ = Vector6::from(&odometry.twist.twist);
        }
        for twist in decode_both::<Twist>(bytes) {
            let _ = Vector6::from(&twist);
        }
        let _ = decode_both::<State>(bytes);
        let _ = decode_both::<SetHoldPoseRequest>(bytes);
        !odometries.is_empty()
    });
}

/// A small recording in the layout `guppy sim --record` and rosbag2 write: odometry, motor
/// forces, a twist, a wrench, a pose, and a topic of another type.
fn mcap_seed(compression: Option<mcap::Compression>, chunked: bool) -> Vec<u8> {
    use guppy_msgs::geometry_msgs::{PoseStamped, WrenchStamped};
    use guppy_msgs::std_msgs::Float32;
    let mut buffer = std::io::Cursor::new(Vec::new());
    let options = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(compression)
        .use_chunks(chunked)
        .chunk_size(Some(4096))
        .compression_threads(0);
    let mut writer = options.create(&mut buffer).expect("writer");
    let mut channel = |topic: &str, schema: &str| {
        let schema = writer.add_schema(schema, "ros2msg", b"").expect("schema");
        writer
            .add_channel(schema, topic, "cdr", &std::collections::BTreeMap::new())
            .expect("channel")
    };
    let ids = [
        channel("/odometry/filtered", "nav_msgs/msg/Odometry"),
        channel("/sim/motor_forces/m_0", "std_msgs/msg/Float32"),
        channel("/cmd_vel", "geometry_msgs/msg/Twist"),
        channel("/w", "geometry_msgs/msg/WrenchStamped"),
        channel("/p", "geometry_msgs/msg/PoseStamped"),
        channel("/rosout", "rcl_interfaces/msg/Log"),
    ];
    let mut odometry = Odometry::default();
    odometry.pose.pose.orientation.w = 1.0;
    for i in 0..20u32 {
        let payloads = [
            guppy_bag::write::cdr(&odometry).expect("cdr"),
            guppy_bag::write::cdr(&Float32 { data: i as f32 }).expect("cdr"),
            guppy_bag::write::cdr(&Twist::default()).expect("cdr"),
            guppy_bag::write::cdr(&WrenchStamped::default()).expect("cdr"),
            guppy_bag::write::cdr(&PoseStamped::default()).expect("cdr"),
            vec![0, 1, 0, 0, 7],
        ];
        for (id, data) in ids.iter().zip(payloads) {
            let header = mcap::records::MessageHeader {
                channel_id: *id,
                sequence: i,
                log_time: u64::from(i) * 20_000_000,
                publish_time: 0,
            };
            writer
                .write_to_known_channel(&header, &data)
                .expect("write");
        }
    }
    writer.finish().expect("finish");
    drop(writer);
    buffer.into_inner()
}

/// An MCAP record: opcode, length (u64 little endian), body.
fn mcap_record(opcode: u8, body: &[u8]) -> Vec<u8> {
    let mut out = vec![opcode];
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(body);
    out
}

/// A u32-length-prefixed string (or map: the same layout).
fn mcap_string(out: &mut Vec<u8>, s: &[u8]) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s);
}

/// A chunk of `records`, zstd-compressed or not, without a CRC.
fn mcap_chunk(zstd: bool, records: &[u8]) -> Vec<u8> {
    let data = if zstd {
        zstd::bulk::compress(records, 3).expect("zstd")
    } else {
        records.to_vec()
    };
    let mut body = [0u64.to_le_bytes(), 0u64.to_le_bytes()].concat();
    body.extend_from_slice(&(records.len() as u64).to_le_bytes());
    body.extend_from_slice(&0u32.to_le_bytes());
    mcap_string(&mut body, if zstd { b"zstd" } else { b"" });
    body.extend_from_slice(&(data.len() as u64).to_le_bytes());
    body.extend_from_slice(&data);
    mcap_record(0x06, &body)
}

/// A metadata record `name` with one entry.
fn mcap_metadata(name: &[u8], key: &[u8], value: &[u8]) -> Vec<u8> {
    let mut body = Vec::new();
    mcap_string(&mut body, name);
    let mut entries = Vec::new();
    mcap_string(&mut entries, key);
    mcap_string(&mut entries, value);
    mcap_string(&mut body, &entries);
    mcap_record(0x0C, &body)
}

/// The odometry schema (1) and a channel `id` on `topic` of it, then `n` odometry messages on
/// it: records for a chunk.
fn odometry_records(id: u16, topic: &[u8], n: u32) -> Vec<u8> {
    let mut schema = 1u16.to_le_bytes().to_vec();
    mcap_string(&mut schema, b"nav_msgs/msg/Odometry");
    mcap_string(&mut schema, b"ros2msg");
    mcap_string(&mut schema, b"");
    let mut channel = id.to_le_bytes().to_vec();
    channel.extend_from_slice(&1u16.to_le_bytes());
    mcap_string(&mut channel, topic);
    mcap_string(&mut channel, b"cdr");
    mcap_string(&mut channel, b"");
    let mut out = [mcap_record(0x03, &schema), mcap_record(0x04, &channel)].concat();
    let mut odometry = Odometry::default();
    odometry.pose.pose.orientation.w = 1.0;
    let payload = guppy_bag::write::cdr(&odometry).expect("cdr");
    for i in 0..n {
        let mut body = id.to_le_bytes().to_vec();
        body.extend_from_slice(&i.to_le_bytes());
        body.extend_from_slice(&(u64::from(i) * 20_000_000).to_le_bytes());
        body.extend_from_slice(&0u64.to_le_bytes());
        body.extend_from_slice(&payload);
        out.extend(mcap_record(0x05, &body));
    }
    out
}

/// Magic, header, `records`, data end, footer, magic: the structures of issue 24 that no
/// writer makes, after a good zstd chunk of odometry so that the file reads.
fn hostile_mcap_seed(records: &[Vec<u8>]) -> Vec<u8> {
    let mut out = b"\x89MCAP0\r\n".to_vec();
    let mut header = Vec::new();
    mcap_string(&mut header, b"ros2");
    mcap_string(&mut header, b"fuzz");
    out.extend(mcap_record(0x01, &header));
    out.extend(mcap_chunk(
        true,
        &odometry_records(1, b"/odometry/filtered", 5),
    ));
    for record in records {
        out.extend_from_slice(record);
    }
    out.extend(mcap_record(0x0F, &0u32.to_le_bytes()));
    out.extend(mcap_record(0x02, &[0; 20]));
    out.extend_from_slice(b"\x89MCAP0\r\n");
    out
}

/// The hostile seeds: nested chunks, metadata and a long topic inside a compressed chunk,
/// top-level metadata, a compressed chunk of tiny messages on an undeclared channel.
fn hostile_mcap_seeds() -> Vec<Vec<u8>> {
    let inner = odometry_records(2, b"/nested", 2);
    let nested = mcap_chunk(false, &mcap_chunk(false, &mcap_chunk(true, &inner)));
    let mut compressed = mcap_metadata(b"in_chunk", b"k", &[b'v'; 2000]);
    compressed.extend(odometry_records(3, &[b't'; 300], 2));
    compressed.extend(mcap_metadata(b"in_chunk_2", b"", b""));
    let mut tiny = Vec::new();
    for i in 0..2000u16 {
        let mut body = (9 + i % 3).to_le_bytes().to_vec();
        body.extend_from_slice(&[0; 20]);
        tiny.extend(mcap_record(0x05, &body));
    }
    vec![
        hostile_mcap_seed(&[nested]),
        hostile_mcap_seed(&[mcap_chunk(true, &compressed)]),
        hostile_mcap_seed(&[
            mcap_metadata(b"guppy_sim_run", b"run", b"hold"),
            mcap_metadata(b"top", &[b'k'; 100], &[b'v'; 5000]),
        ]),
        hostile_mcap_seed(&[mcap_chunk(true, &tiny)]),
    ]
}

/// MCAP bytes -> the recording reader -> the identification's time series: no panic, and a
/// file that reads gives finite series.
#[test]
fn bag_reader() {
    let mut seeds = vec![
        mcap_seed(None, false),
        mcap_seed(None, true),
        mcap_seed(Some(mcap::Compression::Zstd), true),
        mcap_seed(Some(mcap::Compression::Lz4), true),
    ];
    seeds.extend(hostile_mcap_seeds());
    fuzz("bag_reader", &seeds, |bytes| {
        let Ok(recording) = guppy_bag::parse_recording(bytes, "fuzz.mcap") else {
            return false;
        };
        let _ = recording.skipped_lines();
        if let Ok(data) = guppy_lab::identify::from_recording(
            &recording,
            "/odometry/filtered",
            "/sim/motor_forces/m_",
            1,
        ) {
            for o in &data.odometry {
                assert!(o.t_s.is_finite() && o.twist.iter().all(|v| v.is_finite()));
            }
        }
        recording.decoded > 0
    });
}

const REPLAY_SEEDS: [&str; 3] = [
    r#"{"t": 0.0, "cmd_vel": [0.2,0,0,0,0,0.1], "position": [0,0,-1], "orientation": [0,0,0,1], "twist": [0,0,0,0,0,0]}"#,
    r#"{"t": 0.001, "cmd_vel": [0,0,0,0,0,0], "position": [1,2,-3], "orientation": [0,0,0.7071,0.7071], "twist": [0.1,0,0,0,0,0], "enabled": true, "hold": {"type": 1, "position": [1,2,-3]}}"#,
    r#"{"t": 0.002, "cmd_vel": [0,0,0,0,0,0], "position": [0,0,0], "orientation": [0,0,0,1], "twist": [0,0,0,0,0,0], "enabled": false}"#,
];

/// `guppy replay` input lines (JSON) through the controller: whatever the input, no panic, and
/// every thrust written is a finite number (serde_json writes NaN as `null`).
#[test]
fn replay_lines() {
    use guppy_control::controller::ChassisController;
    let params = parse_params_str(PARAMS_FILES[0], DEFAULT_NODE_NAME, "guppy.yaml")
        .expect("guppy.yaml loads")
        .params;
    let template = ChassisController::new(&params).expect("controller");
    let seeds: Vec<Vec<u8>> = vec![
        REPLAY_SEEDS.join("\n").into_bytes(),
        REPLAY_SEEDS[0].as_bytes().to_vec(),
        format!("# comment\n\n{}\n{}\n", REPLAY_SEEDS[1], REPLAY_SEEDS[2]).into_bytes(),
    ];
    fuzz("replay_lines", &seeds, |bytes| {
        let mut controller = template.clone();
        let mut out = Vec::new();
        let result = guppy_config::replay::replay(&mut controller, bytes, &mut out);
        let mut ticks = 0;
        for line in String::from_utf8(out).expect("UTF-8 output").lines() {
            let value: serde_json::Value = serde_json::from_str(line).expect("JSON output");
            let thrust = value["thrust"].as_array().expect("thrust array");
            assert!(
                thrust
                    .iter()
                    .all(|t| t.as_f64().is_some_and(f64::is_finite)),
                "non-finite thrust in {line}"
            );
            ticks += 1;
        }
        result.is_ok() && ticks > 0
    });
}
