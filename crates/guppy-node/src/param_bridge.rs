//! Runtime parameter changes through ros2-client's parameter services (`ros2 param set`).
//!
//! Every controller and node parameter is declared with its value from the params files. A
//! change is validated as a whole ([`ChassisControllerParams::with_updates`], then a trial
//! [`ChassisController::new`]) and rejected with the reason when invalid; an accepted change
//! goes to the control thread through the bounded command queue and is applied between two
//! ticks, all of it at once. Node parameters that only matter at start-up (topics, CAN,
//! `initial_state`) are read-only while the node runs.
//!
//! Each parameter is declared with its `ros2 param describe` descriptor ([`descriptors`]); the
//! non-runtime ones are read-only, and a set of one is refused with the gate's reason.
//!
//! A request naming more than [`MAX_PARAMETERS_PER_REQUEST`] parameters is refused without
//! looking any up, and requests are read up to [`MAX_PARAMETER_REQUEST_BYTES`] (docs/ros2.md).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use guppy_config::{ParamMap, ParamMapExt, ParamValue, ReadWarning};
use guppy_control::controller::ChassisController;
use guppy_control::params::ChassisControllerParams;
use guppy_control::params::spec::{Spec, Value};
use guppy_control::params::table;
use ros2_client::ParameterValue as RosValue;
use ros2_client::parameters::{NumericRange, ParameterDescriptor, ParameterType};

#[cfg(test)]
use crate::config::names as node_names;
use crate::config::{NODE, NodeParams, node_spec, without_node_parameters};
use crate::log_limit::{RateLimit, suppressed_note};
use crate::shared::ControlCommand;

/// ros2-client's six parameter services.
pub const PARAMETER_SERVICES: [&str; 6] = [
    "get_parameters",
    "get_parameter_types",
    "set_parameters",
    "set_parameters_atomically",
    "list_parameters",
    "describe_parameters",
];

/// The most parameters (or `list_parameters` prefixes) one request may name: ten times the
/// node's own parameters and then some, so a request naming every parameter is served, while
/// the work and the reply one request can cause stay bounded. More: `set_parameters` answers
/// each unsuccessful with the reason (count and maximum), the others answer empty lists (as
/// rclcpp answers a request it cannot serve) and the node logs a warning.
pub const MAX_PARAMETERS_PER_REQUEST: usize = 1024;

/// The largest parameter-service request the node reads, bytes (other topics:
/// `GUPPY_DDS_MAX_SAMPLE_BYTES`, 64 KiB). A set of 10 000 parameters of 23-character names is
/// 800 KB, a get of as many 280 KB; larger requests are dropped by DDS before the node sees
/// them (a `warn` line from rustdds), unanswered.
pub const MAX_PARAMETER_REQUEST_BYTES: usize = 1 << 20;

/// A parameter value as ros2-client has it.
pub fn to_ros(value: &ParamValue) -> RosValue {
    match value {
        ParamValue::Bool(v) => RosValue::Boolean(*v),
        ParamValue::Integer(v) => RosValue::Integer(*v),
        ParamValue::Double(v) => RosValue::Double(*v),
        ParamValue::String(v) => RosValue::String(v.clone()),
        ParamValue::BoolArray(v) => RosValue::BooleanArray(v.clone()),
        ParamValue::IntegerArray(v) => RosValue::IntegerArray(v.clone()),
        ParamValue::DoubleArray(v) => RosValue::DoubleArray(v.clone()),
        ParamValue::StringArray(v) => RosValue::StringArray(v.clone()),
    }
}

/// A ros2-client value as ours; `None` for `NotSet` and byte arrays (no parameter here has
/// those types).
pub fn from_ros(value: &RosValue) -> Option<ParamValue> {
    Some(match value {
        RosValue::Boolean(v) => ParamValue::Bool(*v),
        RosValue::Integer(v) => ParamValue::Integer(*v),
        RosValue::Double(v) => ParamValue::Double(*v),
        RosValue::String(v) => ParamValue::String(v.clone()),
        RosValue::BooleanArray(v) => ParamValue::BoolArray(v.clone()),
        RosValue::IntegerArray(v) => ParamValue::IntegerArray(v.clone()),
        RosValue::DoubleArray(v) => ParamValue::DoubleArray(v.clone()),
        RosValue::StringArray(v) => ParamValue::StringArray(v.clone()),
        RosValue::NotSet | RosValue::ByteArray(_) => return None,
    })
}

/// The `ros2 param describe` descriptor of a table entry: its type, the description with
/// unit and default, the rule as additional constraints, read-only unless runtime-settable,
/// and the numeric range where the limits are one closed interval.
pub fn descriptor<S>(spec: &Spec<S>) -> ParameterDescriptor {
    let (param_type, range) = match &spec.value {
        Value::Real { limits, .. } => {
            let closed = limits.min.is_finite()
                && limits.max.is_finite()
                && !limits.min_exclusive
                && !limits.zero_is_off;
            let range = if closed {
                NumericRange::FloatingPointRange {
                    from_value: limits.min,
                    to_value: limits.max,
                    step: 0.0,
                }
            } else {
                NumericRange::NotSpecified
            };
            (ParameterType::Double, range)
        }
        Value::Integer { min, max, .. } => (
            ParameterType::Integer,
            NumericRange::IntegerRange {
                from_value: *min,
                to_value: *max,
                step: 1,
            },
        ),
        Value::Reals { .. } => (ParameterType::DoubleArray, NumericRange::NotSpecified),
        Value::Choice { .. } | Value::Text { .. } => {
            (ParameterType::String, NumericRange::NotSpecified)
        }
        Value::MotorIndices { .. } => (ParameterType::IntegerArray, NumericRange::NotSpecified),
    };
    let unit = if spec.unit.is_empty() {
        String::new()
    } else {
        format!("; unit {}", spec.unit)
    };
    ParameterDescriptor {
        name: spec.name.to_owned(),
        param_type,
        description: format!(
            "{}{unit}; default {}",
            spec.description,
            spec.default_text()
        ),
        additional_constraints: format!("{}: {}", spec.rule_text(), spec.why),
        read_only: !spec.runtime,
        dynamic_typing: false,
        range,
    }
}

/// The descriptor of every controller and node parameter, in table order.
pub fn descriptors() -> Vec<ParameterDescriptor> {
    table::CONTROLLER
        .iter()
        .map(descriptor)
        .chain(NODE.iter().map(descriptor))
        .collect()
}

/// What an accepted change changes.
#[derive(Debug)]
pub enum Change {
    /// Nothing (the value is the one in force).
    None,
    /// The node's parameters (boxed: they are the largest variant by far).
    Node(Box<NodeParams>),
    /// The controller's parameters, with the warnings they raise.
    Controller(Box<ChassisControllerParams>, Vec<ReadWarning>),
}

/// The parameters in force on the ROS side and the way to the control thread.
pub struct ParamGate {
    controller: ChassisControllerParams,
    node: NodeParams,
    commands: Arc<Mutex<rtrb::Producer<ControlCommand>>>,
    sim_publish_hz: Arc<AtomicU64>,
    /// Accepted changes.
    pub accepted: u64,
    /// Rejected changes.
    pub rejected: u64,
    /// One log line a second for the per-request lines, the rest counted (a peer can send
    /// requests as fast as it likes).
    log_limit: RateLimit,
}

impl ParamGate {
    /// A gate starting from the loaded parameters.
    pub fn new(
        controller: ChassisControllerParams,
        node: NodeParams,
        commands: Arc<Mutex<rtrb::Producer<ControlCommand>>>,
        sim_publish_hz: Arc<AtomicU64>,
    ) -> Self {
        Self {
            controller,
            node,
            commands,
            sim_publish_hz,
            accepted: 0,
            rejected: 0,
            log_limit: RateLimit::per_second(),
        }
    }

    /// Every parameter to declare, with its value.
    pub fn declarations(&self) -> Vec<(String, RosValue)> {
        let mut map = self.controller.to_param_map();
        map.merge(self.node.to_param_map());
        map.iter()
            .map(|(name, value)| (name.to_owned(), to_ros(value)))
            .collect()
    }

    /// Whether setting `name` to `value` is acceptable, and what it would change.
    pub fn check(&self, name: &str, value: &RosValue) -> Result<Change, String> {
        let value = from_ros(value)
            .ok_or_else(|| format!("{name}: this type of value is not accepted here"))?;
        if let Some(spec) = node_spec(name) {
            let mut node = self.node.clone();
            node.set(name, &value).map_err(|e| e.to_string())?;
            if node == self.node {
                return Ok(Change::None);
            }
            if !spec.runtime {
                return Err(format!(
                    "{name} is read-only while the node runs: set it in the params file and \
                     restart the node"
                ));
            }
            return Ok(Change::Node(Box::new(node)));
        }
        if table::spec(name).is_some_and(|spec| !spec.runtime) {
            return Err(format!(
                "{name} is read-only while the node runs: set it in the params file and \
                 restart the node"
            ));
        }
        let mut updates = ParamMap::new();
        updates.insert(name, value);
        let (params, warnings) = self
            .controller
            .with_updates(&updates)
            .map_err(|e| e.to_string())?;
        if params == self.controller {
            return Ok(Change::None);
        }
        if params.motor_count() != self.controller.motor_count() {
            return Err(format!(
                "{name}: the number of motors cannot change while the node runs ({} -> {}): \
                 the motor topics are fixed at start-up; restart the node",
                self.controller.motor_count(),
                params.motor_count()
            ));
        }
        ChassisController::new(&params).map_err(|e| format!("{name}: {e}"))?;
        Ok(Change::Controller(
            Box::new(params),
            without_node_parameters(warnings),
        ))
    }

    /// Applies an accepted change: sends it to the control thread and keeps it as in force.
    pub fn apply(&mut self, name: &str, value: &RosValue) -> Result<(), String> {
        let result = self
            .check(name, value)
            .and_then(|change| self.commit(change));
        match &result {
            Ok(()) => {}
            Err(reason) => {
                self.rejected += 1;
                if let Some(left_out) = self.log_limit.check(Instant::now()) {
                    let note = suppressed_note(left_out);
                    tracing::warn!("parameter {name} rejected: {reason}{note}");
                }
            }
        }
        result
    }

    fn push(&self, command: ControlCommand) -> Result<(), String> {
        let mut commands = self
            .commands
            .lock()
            .map_err(|_| "the command queue is unusable".to_owned())?;
        commands
            .push(command)
            .map_err(|_| "the control thread's command queue is full; try again".to_owned())
    }

    fn commit(&mut self, change: Change) -> Result<(), String> {
        match change {
            Change::None => Ok(()),
            Change::Node(node) => {
                if node.cmd_timeout_s != self.node.cmd_timeout_s
                    || node.odom_timeout_s != self.node.odom_timeout_s
                {
                    let settings = node.supervisor_settings();
                    self.push(ControlCommand::Timeouts {
                        cmd_timeout_ns: settings.cmd_timeout_ns,
                        odom_timeout_ns: settings.odom_timeout_ns,
                    })?;
                }
                self.sim_publish_hz
                    .store(node.sim_publish_hz.to_bits(), Ordering::Release);
                self.node = *node;
                self.accepted += 1;
                if let Some(left_out) = self.log_limit.check(Instant::now()) {
                    tracing::info!("node parameters updated{}", suppressed_note(left_out));
                }
                Ok(())
            }
            Change::Controller(params, warnings) => {
                if let Some(left_out) = self.log_limit.check(Instant::now()) {
                    for warning in warnings.iter().take(3) {
                        tracing::warn!("after parameter update: {warning}");
                    }
                    if warnings.len() > 3 || left_out > 0 {
                        tracing::warn!(
                            "after parameter update: {} more warnings{}",
                            warnings.len().saturating_sub(3),
                            suppressed_note(left_out)
                        );
                    }
                }
                // Built here, off the control thread, so swapping it in allocates nothing there.
                let controller = ChassisController::new(&params)
                    .map_err(|e| format!("the controller cannot use these parameters: {e}"))?;
                self.push(ControlCommand::Controller(Box::new(controller)))?;
                self.controller = *params;
                self.accepted += 1;
                if let Some(left_out) = self.log_limit.check(Instant::now()) {
                    let note = suppressed_note(left_out);
                    tracing::info!(
                        "controller parameters updated (applied at the next tick){note}"
                    );
                }
                Ok(())
            }
        }
    }

    /// The controller's parameters in force.
    pub fn controller(&self) -> &ChassisControllerParams {
        &self.controller
    }

    /// The node's parameters in force.
    pub fn node(&self) -> &NodeParams {
        &self.node
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gate() -> (ParamGate, rtrb::Consumer<ControlCommand>) {
        let loaded = guppy_config::Vehicle::Guppy.params().expect("loads");
        let (tx, rx) = rtrb::RingBuffer::new(8);
        let gate = ParamGate::new(
            loaded.params,
            NodeParams::default(),
            Arc::new(Mutex::new(tx)),
            Arc::new(AtomicU64::new(100f64.to_bits())),
        );
        (gate, rx)
    }

    #[test]
    fn declared_values_are_accepted_without_change() {
        let (mut gate, mut rx) = gate();
        for (name, value) in gate.declarations() {
            assert!(
                matches!(gate.check(&name, &value), Ok(Change::None)),
                "{name}"
            );
            gate.apply(&name, &value).expect("no change");
        }
        assert!(rx.pop().is_err(), "nothing sent for unchanged values");
    }

    #[test]
    fn valid_change_goes_to_the_control_thread() {
        let (mut gate, mut rx) = gate();
        gate.apply("robot_mass", &RosValue::Double(36.0))
            .expect("valid");
        match rx.pop() {
            Ok(ControlCommand::Controller(c)) => assert_eq!(c.params().robot_mass, 36.0),
            other => panic!("expected params, got {other:?}"),
        }
        gate.apply(node_names::ODOM_TIMEOUT, &RosValue::Double(0.5))
            .expect("valid");
        assert!(matches!(
            rx.pop(),
            Ok(ControlCommand::Timeouts {
                odom_timeout_ns: 500_000_000,
                ..
            })
        ));
    }

    #[test]
    fn invalid_changes_are_rejected_with_a_reason() {
        let (mut gate, mut rx) = gate();
        let reason = gate
            .apply("robot_mass", &RosValue::Double(-1.0))
            .expect_err("negative mass");
        assert!(reason.contains("robot_mass"), "{reason}");
        let reason = gate
            .apply("motor_lower_bounds", &RosValue::DoubleArray(vec![0.0; 3]))
            .expect_err("wrong length");
        assert!(reason.contains("motor_lower_bounds"), "{reason}");
        let reason = gate
            .apply(node_names::CAN_INTERFACE, &RosValue::String("can1".into()))
            .expect_err("read-only");
        assert!(reason.contains("read-only"), "{reason}");
        let reason = gate
            .apply(node_names::CMD_TIMEOUT, &RosValue::Double(0.0))
            .expect_err("zero timeout");
        assert!(reason.contains("cmd_timeout"), "{reason}");
        assert_eq!(gate.rejected, 4);
        assert!(rx.pop().is_err());
        assert_eq!(gate.controller().robot_mass, 35.0);
    }

    #[test]
    fn values_that_would_stop_the_vehicle_are_refused_at_run_time() {
        let (mut gate, mut rx) = gate();
        for (name, value) in [
            (
                "center_of_buoyancy",
                RosValue::DoubleArray(vec![1e308, 0.0, 0.0]),
            ),
            ("drag_coefficients", RosValue::DoubleArray(vec![1e308; 6])),
            ("drag_areas", RosValue::DoubleArray(vec![1e308; 6])),
        ] {
            let reason = gate.apply(name, &value).expect_err("refused");
            assert!(reason.starts_with(name), "{reason}");
            assert!(reason.contains("1e308"), "{reason}");
        }
        assert!(rx.pop().is_err(), "nothing reached the control thread");
    }

    #[test]
    fn a_large_lambda_is_accepted_with_its_warning() {
        let (gate, _rx) = gate();
        match gate.check("thrust_regularization", &RosValue::Double(5.0)) {
            Ok(Change::Controller(_, warnings)) => assert!(
                warnings
                    .iter()
                    .any(|w| w.to_string().contains("delivered at")),
                "{warnings:?}"
            ),
            other => panic!("expected an accepted change, got {other:?}"),
        }
    }

    #[test]
    fn descriptors_come_from_the_tables() {
        let all = descriptors();
        assert_eq!(all.len(), table::CONTROLLER.len() + NODE.len());
        let by_name = |name: &str| {
            all.iter()
                .find(|d| d.name == name)
                .unwrap_or_else(|| panic!("{name}"))
        };
        let mass = by_name("robot_mass");
        assert!(!mass.read_only);
        assert!(mass.description.contains("kg"), "{}", mass.description);
        assert!(matches!(
            mass.range,
            NumericRange::FloatingPointRange { from_value, to_value, .. }
                if from_value == 0.0 && to_value == 10_000.0
        ));
        let interface = by_name(node_names::CAN_INTERFACE);
        assert!(interface.read_only);
        assert!(matches!(interface.param_type, ParameterType::String));
        let dt = by_name("dt_us");
        assert!(matches!(
            dt.range,
            NumericRange::IntegerRange {
                from_value: 1,
                to_value: 1_000_000,
                ..
            }
        ));
        // Every declared parameter has a descriptor.
        let (gate, _rx) = gate();
        for (name, _) in gate.declarations() {
            by_name(&name);
        }
        // A request naming every parameter ten times over is served (docs/ros2.md).
        assert!(
            MAX_PARAMETERS_PER_REQUEST >= 10 * all.len(),
            "{}",
            all.len()
        );
    }
}
