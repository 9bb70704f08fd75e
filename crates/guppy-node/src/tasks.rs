//! The node's ROS-side tasks, one function each, all run on the one ROS thread by
//! [`crate::node::run_node`]: the three inputs (`/cmd_vel`, odometry, `/state`) into the
//! control thread's cells, the hold-pose service, the output publisher (with the hold
//! target), and the 1 Hz
//! diagnostics. They share the [`RosCounters`] through a `RefCell` (one thread, no locks).

use std::cell::{Cell, RefCell};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use async_io::{Async, Timer};
use futures::{StreamExt, pin_mut};
use guppy_control::VehicleState;
use guppy_control::controller::Odometry;
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::diagnostic_msgs::DiagnosticArray;
use guppy_msgs::geometry_msgs::{PoseStamped, Twist, WrenchStamped};
use guppy_msgs::guppy_msgs::{SetHoldPoseRequest, SetHoldPoseResponse, State};
use guppy_msgs::nav_msgs;
use guppy_msgs::std_msgs::{Float32, MultiArrayDimension, MultiArrayLayout, UInt16MultiArray};
use nalgebra::Vector6;
use ros2_client::{Publisher, Server, Subscription};

use crate::clock::mono_ns;
use crate::diagnostics::{Percentiles, RosCounters, Window, diagnostic_array};
use crate::faults::FaultBoard;
use crate::log_limit::{RateLimit, suppressed_note};
use crate::node::{HOLD_SERVICE, command_from_twist, hold_from_request, odometry_from_msg};
use crate::outputs_ready::OutputsReady;
use crate::param_bridge::ParamGate;
use crate::ros_env::{Exact, MAX_FRAME_ID_BYTES};
use crate::shared::{Acks, ControlCommand, LoopOutputs, Returned, Stamped};
use crate::state_topic::{STATE_TOPIC, StateDedup, unmatched_publishers};
use crate::thrusters::PulseWidths;
use crate::wake::Wake;
use ros2_client::Context;
use ros2_client::dds::rustdds::GUID;

/// How long a hold request waits for the control thread.
const HOLD_ACK_TIMEOUT: Duration = Duration::from_millis(500);

/// Index of each input in [`RosCounters::rejected`].
const CMD: usize = 0;
const ODOM: usize = 1;
const STATE: usize = 2;

fn rejected(counters: &RefCell<RosCounters>, input: usize, oversized: bool) {
    let mut c = counters.borrow_mut();
    c.rejected[input] += 1;
    c.rejected_size += u64::from(oversized);
}

/// `/cmd_vel` into the control thread's command cell (stamped on arrival), waking it.
pub(crate) async fn cmd_input(
    sub: &Subscription<Exact<Twist>>,
    cell: &mut triple_buffer::Input<Stamped<Vector6<f64>>>,
    wake: &Wake,
    counters: &RefCell<RosCounters>,
) {
    let stream = sub.async_stream();
    pin_mut!(stream);
    while let Some(item) = stream.next().await {
        match item {
            Ok((Exact(None), _)) => rejected(counters, CMD, true),
            Ok((Exact(Some(twist)), _)) => match command_from_twist(&twist) {
                Some(v) => {
                    cell.write(Stamped {
                        value: v,
                        received_ns: mono_ns(),
                    });
                    wake.notify();
                    counters.borrow_mut().cmd_received += 1;
                }
                None => rejected(counters, CMD, false),
            },
            Err(_) => counters.borrow_mut().read_errors += 1,
        }
    }
}

/// Odometry into the control thread's odometry cell (stamped on arrival), waking it.
pub(crate) async fn odom_input(
    sub: &Subscription<Exact<nav_msgs::Odometry>>,
    cell: &mut triple_buffer::Input<Stamped<Odometry>>,
    wake: &Wake,
    counters: &RefCell<RosCounters>,
) {
    let stream = sub.async_stream();
    pin_mut!(stream);
    while let Some(item) = stream.next().await {
        match item {
            Ok((Exact(Some(msg)), _))
                if msg.header.frame_id.len() <= MAX_FRAME_ID_BYTES
                    && msg.child_frame_id.len() <= MAX_FRAME_ID_BYTES =>
            {
                match odometry_from_msg(&msg) {
                    Some(odometry) => {
                        cell.write(Stamped {
                            value: odometry,
                            received_ns: mono_ns(),
                        });
                        wake.notify();
                        counters.borrow_mut().odom_received += 1;
                    }
                    None => rejected(counters, ODOM, false),
                }
            }
            Ok(_) => rejected(counters, ODOM, true),
            Err(_) => counters.borrow_mut().read_errors += 1,
        }
    }
}

/// The two `/state` subscriptions ([`crate::state_topic`]).
pub(crate) struct StateReaders {
    /// Reliable, transient-local, keep last 1: latched states, the one before we joined too.
    pub latched: Subscription<Exact<State>>,
    /// Best effort, volatile: every publisher with compatible policies.
    pub volatile: Subscription<Exact<State>>,
}

/// `/state` (both subscriptions, each sample once) into the control thread's state cell.
pub(crate) async fn state_input(
    readers: &StateReaders,
    cell: &mut triple_buffer::Input<Stamped<Option<VehicleState>>>,
    counters: &RefCell<RosCounters>,
) {
    let latched = readers.latched.async_stream();
    let volatile = readers.volatile.async_stream();
    pin_mut!(latched);
    pin_mut!(volatile);
    let mut stream = futures::stream::select(latched, volatile);
    let mut dedup = StateDedup::new();
    // A line per change of state (at most 10 a second), none for repeats; bad values at most
    // once a second: a peer must not turn each message into a log line.
    let mut logged_state = None;
    let mut change_log = RateLimit::new(Duration::from_millis(100));
    let mut bad_log = RateLimit::per_second();
    while let Some(item) = stream.next().await {
        let msg = match item {
            Ok((sample, info)) => {
                if !dedup.is_new(info.publisher_gid(), info.sequence_number()) {
                    continue;
                }
                match sample {
                    Exact(Some(msg)) => msg,
                    Exact(None) => {
                        rejected(counters, STATE, true);
                        continue;
                    }
                }
            }
            Err(_) => {
                counters.borrow_mut().read_errors += 1;
                continue;
            }
        };
        let Some(state) = VehicleState::from_u8(msg.state) else {
            rejected(counters, STATE, false);
            if let Some(left_out) = bad_log.check(Instant::now()) {
                tracing::warn!(
                    "/state {} is no guppy_msgs/State value{}",
                    msg.state,
                    suppressed_note(left_out)
                );
            }
            continue;
        };
        cell.write(Stamped {
            value: Some(state),
            received_ns: mono_ns(),
        });
        counters.borrow_mut().state_received += 1;
        if logged_state != Some(state)
            && let Some(left_out) = change_log.check(Instant::now())
        {
            logged_state = Some(state);
            tracing::info!("state {state}{}", suppressed_note(left_out));
        }
    }
}

/// Once a second: the `/state` publishers that reach neither subscription, counted for
/// `/diagnostics` and each logged when first seen (at most one line a second).
pub(crate) async fn state_publishers(context: &Context, counters: &RefCell<RosCounters>) {
    let mut reported: Vec<GUID> = Vec::new();
    let mut log = RateLimit::per_second();
    loop {
        Timer::after(Duration::from_secs(1)).await;
        let unmatched = unmatched_publishers(&context.domain_participant().discovered_writers());
        counters.borrow_mut().state_publishers_unmatched = unmatched.len() as u64;
        for (guid, why) in &unmatched {
            if !reported.contains(guid)
                && let Some(left_out) = log.check(Instant::now())
            {
                tracing::warn!(
                    "a {STATE_TOPIC} publisher ({guid:?}) cannot reach this node: {why}; its \
                     states are not received{}",
                    suppressed_note(left_out)
                );
                reported.push(*guid);
            }
        }
        reported.retain(|g| unmatched.iter().any(|(u, _)| u == g));
    }
}

/// What the hold service hands the control thread and hears back from it.
pub(crate) struct HoldLink<'a> {
    /// The control thread's command queue (shared with the parameter gate).
    pub commands: &'a Mutex<rtrb::Producer<ControlCommand>>,
    /// Its acknowledgements.
    pub acks: &'a Acks,
    /// The last request id used.
    pub ids: Cell<u64>,
    /// One log line a second for the per-request lines (a peer may call as fast as it likes).
    pub log_limit: Cell<RateLimit>,
}

impl HoldLink<'_> {
    /// `Some(lines left out since the last one)` when a line may be logged now.
    fn log_due(&self) -> Option<u64> {
        let mut limit = self.log_limit.get();
        let due = limit.check(Instant::now());
        self.log_limit.set(limit);
        due
    }
}

/// `/reset_holding_pose`: each request is queued for the control thread, and answered once
/// the thread has taken it (or refused it, or after [`HOLD_ACK_TIMEOUT`]).
pub(crate) async fn hold_service(
    server: &Server<SetHoldPoseRequest, SetHoldPoseResponse>,
    link: &HoldLink<'_>,
    counters: &RefCell<RosCounters>,
) {
    let stream = server.receive_request_stream();
    pin_mut!(stream);
    while let Some(item) = stream.next().await {
        let Ok((request_id, request)) = item else {
            counters.borrow_mut().read_errors += 1;
            continue;
        };
        counters.borrow_mut().hold_requests += 1;
        match hold_from_request(&request) {
            Err(reason) => {
                counters.borrow_mut().hold_rejected += 1;
                if let Some(left_out) = link.log_due() {
                    let note = suppressed_note(left_out);
                    tracing::warn!("{HOLD_SERVICE}: request refused: {reason}{note}");
                }
            }
            Ok(command) => {
                let id = link.ids.get() + 1;
                link.ids.set(id);
                let pushed = link
                    .commands
                    .lock()
                    .map(|mut q| q.push(ControlCommand::Hold { id, command }).is_ok())
                    .unwrap_or(false);
                if pushed {
                    await_hold_ack(link, id, command.kind).await;
                } else {
                    counters.borrow_mut().hold_rejected += 1;
                    if let Some(left_out) = link.log_due() {
                        let note = suppressed_note(left_out);
                        tracing::warn!("{HOLD_SERVICE}: the control queue is full{note}");
                    }
                }
            }
        }
        if server
            .async_send_response(request_id, SetHoldPoseResponse::default())
            .await
            .is_err()
        {
            counters.borrow_mut().publish_errors += 1;
        }
    }
}

/// Waits (polling every 1 ms, at most [`HOLD_ACK_TIMEOUT`]) for the control thread to take
/// hold request `id`, and logs what became of it (rate-limited).
async fn await_hold_ack(link: &HoldLink<'_>, id: u64, kind: impl std::fmt::Debug + Copy) {
    let deadline = Instant::now() + HOLD_ACK_TIMEOUT;
    loop {
        let (done, applied) = link.acks.last_hold();
        if done >= id {
            match (link.log_due(), applied) {
                (Some(left_out), true) => tracing::info!(
                    "{HOLD_SERVICE}: {kind:?} hold target set{}",
                    suppressed_note(left_out)
                ),
                (Some(left_out), false) => tracing::warn!(
                    "{HOLD_SERVICE}: request dropped: thrust is off (state, odometry); the \
                     target is taken at the current pose when control resumes{}",
                    suppressed_note(left_out)
                ),
                (None, _) => {}
            }
            return;
        }
        if Instant::now() > deadline {
            if let Some(left_out) = link.log_due() {
                tracing::warn!(
                    "{HOLD_SERVICE}: the control thread did not take the request in \
                     {HOLD_ACK_TIMEOUT:?}{}",
                    suppressed_note(left_out)
                );
            }
            return;
        }
        Timer::after(Duration::from_millis(1)).await;
    }
}

/// The node's publishers.
pub(crate) struct Outputs {
    /// `/sim/motor_forces/m_i`, one per motor.
    pub forces: Vec<Publisher<Float32>>,
    /// `<node>/wrench_desired`.
    pub desired: Publisher<WrenchStamped>,
    /// `<node>/wrench_achieved`.
    pub achieved: Publisher<WrenchStamped>,
    /// `<node>/hold_target`.
    pub hold_target: Publisher<PoseStamped>,
    /// `<node>/thruster_pulses`.
    pub pulses: Publisher<UInt16MultiArray>,
    /// What goes on it.
    pub pulse_widths: PulseWidths,
    /// `/diagnostics`.
    pub diagnostics: Publisher<DiagnosticArray>,
    /// `<node>/thruster_faults` (latched).
    pub thruster_faults: Publisher<DiagnosticArray>,
}

impl Outputs {
    /// Publishes these thrusts, pulse widths (us) and wrenches; returns how many
    /// publications failed.
    pub(crate) fn publish(
        &self,
        thrust_n: &[f64],
        pulses_us: Vec<u16>,
        desired: &Vector6<f64>,
        achieved: &Vector6<f64>,
    ) -> u64 {
        let mut failed = 0;
        for (publisher, thrust) in self.forces.iter().zip(thrust_n) {
            let data = *thrust as f32;
            failed += u64::from(publisher.publish(Float32 { data }).is_err());
        }
        failed += u64::from(self.pulses.publish(pulse_msg(pulses_us)).is_err());
        let stamp = Time::now();
        failed += u64::from(self.desired.publish(wrench_msg(desired, stamp)).is_err());
        failed += u64::from(self.achieved.publish(wrench_msg(achieved, stamp)).is_err());
        failed
    }
}

impl Outputs {
    /// Publishes the hold target (world pose, `odom`) if one is in force; while none is
    /// (thrust off, every axis commanded) nothing is sent. Returns the failed publications.
    pub(crate) fn publish_hold_target(&self, out: &LoopOutputs) -> u64 {
        if !out.holding {
            return 0;
        }
        let target = &out.hold_target;
        let message = PoseStamped {
            header: guppy_msgs::std_msgs::Header {
                stamp: Time::now(),
                frame_id: "odom".to_owned(),
            },
            pose: guppy_msgs::geometry_msgs::Pose {
                position: (&target.position).into(),
                orientation: (&target.orientation).into(),
            },
        };
        u64::from(self.hold_target.publish(message).is_err())
    }
}

/// The pulse widths (us) as one `motor` dimension.
fn pulse_msg(pulses_us: Vec<u16>) -> UInt16MultiArray {
    let motors = u32::try_from(pulses_us.len()).unwrap_or(u32::MAX);
    UInt16MultiArray {
        layout: MultiArrayLayout {
            dim: vec![MultiArrayDimension {
                label: "motor".to_owned(),
                size: motors,
                stride: motors,
            }],
            data_offset: 0,
        },
        data: pulses_us,
    }
}

/// A wrench (N, N m) in `base_link`.
pub(crate) fn wrench_msg(w: &Vector6<f64>, stamp: Time) -> WrenchStamped {
    WrenchStamped {
        header: guppy_msgs::std_msgs::Header {
            stamp,
            frame_id: "base_link".to_owned(),
        },
        wrench: w.into(),
    }
}

/// What the publisher and diagnostics read from the control thread.
pub(crate) struct LoopReaders {
    /// The loop's latest outputs.
    pub outputs: RefCell<triple_buffer::Output<LoopOutputs>>,
    /// Wake-up lateness samples (ns).
    pub lateness: RefCell<rtrb::Consumer<u32>>,
    /// Parameter sets the control thread has finished with.
    pub returned: RefCell<rtrb::Consumer<Returned>>,
    /// Lateness samples of the current diagnostics window (capacity fixed at start).
    pub window_samples: RefCell<Vec<u64>>,
}

impl LoopReaders {
    /// The readers of these ends, with room for 8192 lateness samples per window.
    pub(crate) fn new(
        outputs: triple_buffer::Output<LoopOutputs>,
        lateness: rtrb::Consumer<u32>,
        returned: rtrb::Consumer<Returned>,
    ) -> Self {
        Self {
            outputs: RefCell::new(outputs),
            lateness: RefCell::new(lateness),
            returned: RefCell::new(returned),
            window_samples: RefCell::new(Vec::with_capacity(8192)),
        }
    }
}

/// Closest two publications of the outputs come (so at most 2000 a second, whatever the input
/// rate or `sim_publish_hz`): a flood of inputs (the control thread ticks up to 10 000 times a
/// second) must not become ten times as many DDS messages.
pub const MIN_PUBLISH_GAP: Duration = Duration::from_micros(500);

/// Why the publisher published.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cause {
    /// A tick used a new input.
    Input,
    /// `1 / sim_publish_hz` passed without one.
    KeepAlive,
}

/// Publishes the loop's outputs right after each tick that used a new input (at most one
/// publication per [`MIN_PUBLISH_GAP`]), and between inputs as a keep-alive once
/// `1 / sim_publish_hz` has passed since the last publication (read each time, so
/// `ros2 param set` takes effect at once); gathers lateness samples and frees returned
/// parameter sets.
pub(crate) async fn publisher(
    outputs: &Outputs,
    readers: &LoopReaders,
    ready: &Async<Arc<OutputsReady>>,
    sim_publish_hz: &AtomicU64,
    counters: &RefCell<RosCounters>,
) {
    let mut last = Instant::now();
    loop {
        let hz = f64::from_bits(sim_publish_hz.load(Ordering::Acquire));
        let period = Duration::from_secs_f64(1.0 / hz).max(MIN_PUBLISH_GAP);
        let cause = next_cause(ready, last + period).await;
        if cause == Cause::Input {
            ready.get_ref().take();
            let earliest = last + MIN_PUBLISH_GAP;
            if Instant::now() < earliest {
                Timer::at(earliest).await;
            }
        }
        let out = *readers.outputs.borrow_mut().read();
        last = Instant::now();
        let failed = outputs.publish(
            &out.thrust_n,
            outputs.pulse_widths.of(&out),
            &out.wrench_desired,
            &out.wrench_achieved,
        ) + outputs.publish_hold_target(&out);
        {
            let mut c = counters.borrow_mut();
            c.publish_errors += failed;
            match cause {
                Cause::Input => c.input_publications += 1,
                Cause::KeepAlive => c.keepalive_publications += 1,
            }
        }
        drain(readers);
    }
}

/// Waits for the control thread's notification or the keep-alive deadline.
async fn next_cause(ready: &Async<Arc<OutputsReady>>, keepalive: Instant) -> Cause {
    let timer = Timer::at(keepalive);
    let readable = ready.readable();
    pin_mut!(readable);
    match futures::future::select(timer, readable).await {
        futures::future::Either::Left(_) => Cause::KeepAlive,
        // An error here would be the eventfd's: publish anyway, the keep-alive still paces.
        futures::future::Either::Right(_) => Cause::Input,
    }
}

/// Moves the lateness samples into the diagnostics window and frees the parameter sets the
/// control thread has finished with.
fn drain(readers: &LoopReaders) {
    let mut samples = readers.window_samples.borrow_mut();
    let mut lateness = readers.lateness.borrow_mut();
    while let Ok(sample) = lateness.pop() {
        if samples.len() < samples.capacity() {
            samples.push(u64::from(sample));
        }
    }
    while readers.returned.borrow_mut().pop().is_ok() {}
}

/// The 1 Hz `/diagnostics` message, from the loop's counters, the window's lateness and the
/// ROS-side and parameter counters.
pub(crate) async fn diagnostics(
    fq_name: &str,
    outputs: &Outputs,
    readers: &LoopReaders,
    gate: &Arc<Mutex<ParamGate>>,
    faults: &RefCell<FaultBoard>,
    counters: &RefCell<RosCounters>,
) {
    let mut window = Window::default();
    let mut window_start = Instant::now();
    let mut next = Instant::now() + Duration::from_secs(1);
    loop {
        Timer::at(next).await;
        next += Duration::from_secs(1);
        let out = *readers.outputs.borrow_mut().read();
        let mut samples = std::mem::take(&mut *readers.window_samples.borrow_mut());
        window.lateness_ns = Percentiles::of(&mut samples);
        samples.clear();
        *readers.window_samples.borrow_mut() = samples;
        window.seconds = window_start.elapsed().as_secs_f64();
        if let Ok(gate) = gate.lock() {
            window.params_accepted = gate.accepted;
            window.params_rejected = gate.rejected;
        }
        let mut message = diagnostic_array(fq_name, &out, &window, &counters.borrow(), Time::now());
        message.status.push(faults.borrow().status(fq_name));
        if outputs.diagnostics.publish(message).is_err() {
            counters.borrow_mut().publish_errors += 1;
        }
        window.start = out.counters;
        window_start = Instant::now();
    }
}
