//! Station keeping: a pose PID on the axes whose command is inside its deadband.
//!
//! The hold target is a world pose (position in `odom`, ENU, m; orientation world <- body).
//! Every tick the error is expressed in the body frame:
//! - position: `R^T (p_target - p)`;
//! - orientation: the rotation vector of `q^-1 q_target` (the log map of the error quaternion,
//!   taken along the shortest path, exact for any angle up to 180 degrees), body axes, rad.
//!
//! Each body axis is in one of three modes:
//! - **tracking**: its command is outside the deadband; the velocity loop follows the command
//!   and the target's part on that axis moves with the vehicle (that error component is zeroed
//!   and the target rebuilt from it);
//! - **settling**: the command has just come back inside the deadband; the velocity loop brakes
//!   to zero and the target still moves with the vehicle, until the vehicle is at rest on that
//!   axis (speed below the capture speed) or the capture timeout passes. The target is then
//!   taken where the vehicle stopped, so releasing the stick never pulls the vehicle back to
//!   where the stick was released (no bounce-back);
//! - **holding**: the pose PID drives that axis's error to zero.
//!
//! Roll and pitch are coupled ("applied in pairs"): they hold only together. If either is
//! commanded, both track; they settle together and start holding when both are at rest. Yaw and
//! the three linear axes are independent.

use crate::params::PidGains;
use crate::pid::{Pid, PidLimits, Saturation};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

/// A pose: world position (m, ENU) and orientation world <- body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position of the body origin in the world frame (m).
    pub position: Vector3<f64>,
    /// Orientation, world <- body.
    pub orientation: UnitQuaternion<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self {
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
        }
    }
}

/// How a `SetHoldPose` request's pose is read (the service's `type` constants).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HoldType {
    /// 0: hold the current pose; the request's pose is ignored.
    Reset,
    /// 1: hold the given pose, world frame.
    Global,
    /// 2: the given pose is an offset in the body frame: target position `p + R(q) dp`,
    /// orientation `q dq`.
    Local,
    /// 3: the given pose is an offset in world axes: target position `p + dp`,
    /// orientation `dq q`.
    Relative,
}

impl HoldType {
    /// From the service's `uint8 type`; `None` for an unknown value.
    pub fn from_u8(value: u8) -> Option<Self> {
        match value {
            0 => Some(Self::Reset),
            1 => Some(Self::Global),
            2 => Some(Self::Local),
            3 => Some(Self::Relative),
            _ => None,
        }
    }
}

/// A request to change the hold target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldCommand {
    /// How to read `pose`.
    pub kind: HoldType,
    /// The pose or offset.
    pub pose: Pose,
}

impl HoldCommand {
    /// The target this command sets when the vehicle is at `current`.
    pub fn target(&self, current: &Pose) -> Pose {
        match self.kind {
            HoldType::Reset => *current,
            HoldType::Global => self.pose,
            HoldType::Local => Pose {
                position: current.position + current.orientation * self.pose.position,
                orientation: current.orientation * self.pose.orientation,
            },
            HoldType::Relative => Pose {
                position: current.position + self.pose.position,
                orientation: self.pose.orientation * current.orientation,
            },
        }
    }
}

/// The mode of one axis.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum AxisMode {
    /// Commanded: velocity tracking, target follows the vehicle.
    Tracking,
    /// Released, braking; the target follows the vehicle until it is at rest.
    Settling {
        /// Time since the release (s).
        elapsed_s: f64,
    },
    /// Holding the target.
    #[default]
    Holding,
}

/// Settings of the station keeper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StationKeepingSettings {
    /// Pose PID gains for x, y, z (N per m).
    pub linear_gains: PidGains,
    /// Pose PID gains for roll, pitch, yaw (N m per rad).
    pub angular_gains: PidGains,
    /// Integral limits and derivative filter of each axis.
    pub limits: [PidLimits; 6],
    /// An axis holds when its |command| is below this (m/s, rad/s).
    pub deadband: Vector6<f64>,
    /// A settling axis captures its target once its speed is below this (m/s, rad/s).
    pub capture_speed: Vector6<f64>,
    /// A settling axis captures its target after this long at the latest (s).
    pub capture_timeout_s: f64,
    /// Largest error the PID of each axis acts on (m, rad); 0 = no limit.
    pub error_limit: Vector6<f64>,
}

/// Output of one station-keeping update.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct HoldOutput {
    /// The hold wrench, body FLU (N, N m); zero on axes that do not hold.
    pub wrench: Vector6<f64>,
    /// Pose error on each body axis (m, rad), after the non-holding axes were zeroed.
    pub error: Vector6<f64>,
    /// Which axes hold.
    pub locked: [bool; 6],
}

/// State of the station keeper: the target, each axis's mode and its pose PID.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StationKeeper {
    target: Pose,
    modes: [AxisMode; 6],
    pids: [Pid; 6],
    /// Axes without a pose measurement this tick ([`Self::set_pose_free`]).
    free: [bool; 6],
    /// The same, the tick before.
    was_free: [bool; 6],
    /// Axes whose target is taken where the vehicle is at the next update only.
    recapture: [bool; 6],
    /// Free axes whose target a hold request set: kept when the measurement returns.
    requested: [bool; 6],
    /// Each pose integral low-passed over [`LEARNED_TIME_CONSTANT_S`] while its axis has held
    /// one target for [`LEARNED_AFTER_S`]: the steady disturbance, without the transients of
    /// a new target (in a waypoint run the integral also holds the lag behind each leg).
    learned: [f64; 6],
    /// How long (s) each axis has held its present target.
    held_for_s: [f64; 6],
}

/// A held axis faster than this many times its capture speed is moving toward its target
/// (a new hold target, a hold request's step): its pose integral holds still. Twice the
/// capture speed keeps the measurement noise of an axis at rest (about half of it) from
/// stopping the integral that holds a steady current.
pub const MOVING_FACTOR: f64 = 2.0;

/// Time constant (s) of the learned disturbance ([`StationKeeper::learned`]): long against a
/// hold step's settling (a few seconds), short against a current's changes.
pub const LEARNED_TIME_CONSTANT_S: f64 = 10.0;

/// How long (s) an axis holds one target before its integral counts as the steady
/// disturbance: a hold step settles in a few seconds.
pub const LEARNED_AFTER_S: f64 = 5.0;

const ROLL: usize = 3;
const PITCH: usize = 4;

impl StationKeeper {
    /// Holds `pose` on every axis (the state after enabling).
    pub fn reset(&mut self, pose: &Pose) {
        *self = Self {
            target: *pose,
            ..Self::default()
        };
    }

    /// The hold target.
    pub fn target(&self) -> &Pose {
        &self.target
    }

    /// Each pose PID's integral term (N, N m, body axes): what holding has learned of the
    /// steady disturbances (current, buoyancy error).
    pub fn integrals(&self) -> [f64; 6] {
        std::array::from_fn(|k| self.pids[k].integral())
    }

    /// Starts axis `axis`'s pose integral at `value` (N or N m, clamped to `+-limit`): the
    /// disturbance the velocity loop has been holding, handed over when the axis captures
    /// its target.
    pub fn set_integral(&mut self, axis: usize, value: f64, limit: f64) {
        if let Some(pid) = self.pids.get_mut(axis) {
            pid.set_integral(value, limit);
        }
    }

    /// Marks the axes that have no pose measurement from the next update on (odometry lost,
    /// x and y from no sensor): they hold nothing. When the measurement returns the target is
    /// taken where the vehicle is then (what it did meanwhile was not seen, so holding the old
    /// target could mean a jump), unless a hold request set it meanwhile (a waypoint given
    /// during the gap is gone to once the position is known again).
    pub fn set_pose_free(&mut self, free: [bool; 6]) {
        self.free = free;
    }

    /// Takes the target of the marked axes where the vehicle is at the next update (their
    /// measurement changed source, whose frame may not be the old one's); their integrals are
    /// kept, so a learned disturbance stays compensated.
    pub fn recapture(&mut self, axes: [bool; 6]) {
        self.recapture = axes;
    }

    /// Each axis's mode.
    pub fn modes(&self) -> &[AxisMode; 6] {
        &self.modes
    }

    /// Applies a hold command at the current pose: the new target is held on every axis that is
    /// not commanded (commanded axes keep following the vehicle).
    pub fn apply(&mut self, command: &HoldCommand, current: &Pose) {
        self.target = command.target(current);
        self.held_for_s = [0.0; 6];
        self.requested = self.free;
        for (mode, pid) in self.modes.iter_mut().zip(self.pids.iter_mut()) {
            if *mode != AxisMode::Holding {
                *mode = AxisMode::Holding;
                pid.reset();
            }
        }
    }

    /// Moves each axis's mode on (tracking while commanded, settling after a release, holding
    /// once at rest or timed out). Returns the axes whose target follows the vehicle this tick.
    fn advance_modes(
        &mut self,
        settings: &StationKeepingSettings,
        command: &Vector6<f64>,
        twist: &Vector6<f64>,
        dt_s: f64,
    ) -> [bool; 6] {
        let mut commanded: [bool; 6] =
            std::array::from_fn(|k| command[k].abs() >= settings.deadband[k]);
        let pair_commanded = commanded[ROLL] || commanded[PITCH];
        commanded[ROLL] = pair_commanded;
        commanded[PITCH] = pair_commanded;
        let mut at_rest: [bool; 6] =
            std::array::from_fn(|k| twist[k].abs() < settings.capture_speed[k]);
        let pair_at_rest = at_rest[ROLL] && at_rest[PITCH];
        at_rest[ROLL] = pair_at_rest;
        at_rest[PITCH] = pair_at_rest;

        // Axes that capture their target this tick take it where the vehicle is now.
        let mut follow = [false; 6];
        for k in 0..6 {
            let previous = self.modes[k];
            self.modes[k] = match (previous, commanded[k]) {
                (_, true) => AxisMode::Tracking,
                (AxisMode::Tracking, false) => AxisMode::Settling { elapsed_s: 0.0 },
                (AxisMode::Settling { elapsed_s }, false) => {
                    let elapsed_s = elapsed_s + dt_s;
                    if at_rest[k] || elapsed_s >= settings.capture_timeout_s {
                        AxisMode::Holding
                    } else {
                        AxisMode::Settling { elapsed_s }
                    }
                }
                (AxisMode::Holding, false) => AxisMode::Holding,
            };
            follow[k] = previous != AxisMode::Holding || self.modes[k] != AxisMode::Holding;
        }
        follow
    }

    /// One update: modes from the command, target following on the axes that do not hold, then
    /// the pose PID on the axes that do.
    pub fn update(
        &mut self,
        settings: &StationKeepingSettings,
        command: &Vector6<f64>,
        pose: &Pose,
        twist: &Vector6<f64>,
        dt_s: f64,
        saturation: &[Saturation; 6],
    ) -> HoldOutput {
        let mut follow = self.advance_modes(settings, command, twist, dt_s);
        for (k, follows) in follow.iter_mut().enumerate() {
            let regained = self.was_free[k] && !self.free[k];
            *follows |= (self.recapture[k] || regained) && !self.requested[k];
            if !self.free[k] {
                self.requested[k] = false;
            }
        }
        self.was_free = self.free;
        self.recapture = [false; 6];
        let locked: [bool; 6] =
            std::array::from_fn(|k| self.modes[k] == AxisMode::Holding && !self.free[k]);

        // Error in body axes; the axes that follow take the vehicle's own value, which moves
        // their part of the target with the vehicle.
        let to_body = pose.orientation.inverse();
        let mut position_error = to_body * (self.target.position - pose.position);
        let mut rotation_error = (to_body * self.target.orientation).scaled_axis();
        for k in 0..3 {
            if follow[k] {
                position_error[k] = 0.0;
            }
            if follow[k + 3] {
                rotation_error[k] = 0.0;
            }
        }
        self.target = Pose {
            position: pose.position + pose.orientation * position_error,
            orientation: pose.orientation * UnitQuaternion::from_scaled_axis(rotation_error),
        };

        let mut output = HoldOutput {
            locked,
            ..HoldOutput::default()
        };
        for k in 0..6 {
            output.error[k] = if k < 3 {
                position_error[k]
            } else {
                rotation_error[k - 3]
            };
            if !locked[k] {
                if self.free[k] && self.modes[k] == AxisMode::Holding {
                    // No pose measurement: nothing to hold, but what holding learned of the
                    // steady disturbances (a current, a buoyancy error) still acts, held
                    // still until the measurement returns.
                    output.wrench[k] = self.learned[k];
                } else {
                    self.pids[k].reset();
                    self.learned[k] = 0.0;
                }
                continue;
            }
            let gains = if k < 3 {
                &settings.linear_gains
            } else {
                &settings.angular_gains
            };
            let limit = settings.error_limit[k];
            let error = if limit > 0.0 {
                output.error[k].clamp(-limit, limit)
            } else {
                output.error[k]
            };
            // While the axis moves toward its target the error is the response's lag, not a
            // disturbance: integrated, it would come out as overshoot (a hold step).
            let moving = twist[k].abs() > MOVING_FACTOR * settings.capture_speed[k];
            let saturation = if moving {
                Saturation::Both
            } else {
                saturation[k]
            };
            output.wrench[k] = self.pids[k]
                .update_with_rate(
                    gains,
                    &settings.limits[k],
                    error,
                    twist[k],
                    dt_s,
                    saturation,
                )
                .output();
            self.held_for_s[k] = if follow[k] {
                0.0
            } else {
                self.held_for_s[k] + dt_s
            };
            if self.held_for_s[k] >= LEARNED_AFTER_S && !moving {
                let gain = (dt_s / LEARNED_TIME_CONSTANT_S).min(1.0);
                self.learned[k] += gain * (self.pids[k].integral() - self.learned[k]);
            }
        }
        output
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn settings() -> StationKeepingSettings {
        StationKeepingSettings {
            linear_gains: PidGains::new(100.0, 0.0, 0.0),
            angular_gains: PidGains::new(10.0, 0.0, 0.0),
            limits: [PidLimits {
                integral_limit: 10.0,
                derivative_filter_s: 0.0,
            }; 6],
            deadband: Vector6::repeat(0.1),
            capture_speed: Vector6::repeat(0.02),
            capture_timeout_s: 2.0,
            error_limit: Vector6::zeros(),
        }
    }

    fn yawed(yaw: f64, position: Vector3<f64>) -> Pose {
        Pose {
            position,
            orientation: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        }
    }

    const NO_SATURATION: [Saturation; 6] = [Saturation::None; 6];

    #[test]
    fn position_error_is_expressed_in_the_body_frame() {
        // Vehicle yawed 90 degrees (nose along world +y); target 1 m along world +y, i.e. 1 m
        // ahead: surge force +100 N, no sway.
        let mut keeper = StationKeeper::default();
        let pose = yawed(FRAC_PI_2, Vector3::zeros());
        keeper.reset(&Pose {
            position: Vector3::new(0.0, 1.0, 0.0),
            orientation: pose.orientation,
        });
        let out = keeper.update(
            &settings(),
            &Vector6::zeros(),
            &pose,
            &Vector6::zeros(),
            0.01,
            &NO_SATURATION,
        );
        assert!((out.wrench[0] - 100.0).abs() < 1e-9, "{}", out.wrench);
        assert!(out.wrench[1].abs() < 1e-9);
        assert_eq!(out.locked, [true; 6]);
    }

    /// With a 0.5 m limit on x, a target 3 m ahead pulls with 100 N/m x 0.5 m, not 300 N; the
    /// error reported and the target stay as they are; y, without a limit, gets its whole error.
    #[test]
    fn the_error_limit_bounds_the_pull_not_the_target() {
        let mut keeper = StationKeeper::default();
        let target = Pose {
            position: Vector3::new(3.0, 2.0, 0.0),
            orientation: UnitQuaternion::identity(),
        };
        keeper.reset(&target);
        let mut s = settings();
        s.error_limit[0] = 0.5;
        let out = keeper.update(
            &s,
            &Vector6::zeros(),
            &Pose::default(),
            &Vector6::zeros(),
            0.01,
            &NO_SATURATION,
        );
        assert!((out.wrench[0] - 50.0).abs() < 1e-9, "{}", out.wrench);
        assert!((out.wrench[1] - 200.0).abs() < 1e-9, "{}", out.wrench);
        assert!((out.error[0] - 3.0).abs() < 1e-12, "{}", out.error);
        assert_eq!(keeper.target().position, target.position);
    }

    /// Target 1 m ahead, Ki 50 N/(m s): at rest the integral grows by 50 x 1 m x 0.01 s per
    /// update; moving toward it faster than twice the capture speed (0.05 > 0.04 m/s) it holds
    /// still; at 0.03 m/s (noise at rest) it grows again.
    #[test]
    fn the_pose_integral_holds_still_while_the_axis_moves() {
        let mut s = settings();
        s.linear_gains = PidGains::new(100.0, 50.0, 0.0);
        let mut keeper = StationKeeper::default();
        keeper.reset(&Pose {
            position: Vector3::new(1.0, 0.0, 0.0),
            orientation: UnitQuaternion::identity(),
        });
        let here = Pose::default();
        let mut twist = Vector6::zeros();
        let step = |keeper: &mut StationKeeper, twist: &Vector6<f64>| {
            keeper.update(&s, &Vector6::zeros(), &here, twist, 0.01, &NO_SATURATION);
            keeper.integrals()[0]
        };
        let at_rest = step(&mut keeper, &twist);
        assert!((at_rest - 0.5).abs() < 1e-12, "{at_rest}");
        twist[0] = 0.05;
        assert_eq!(step(&mut keeper, &twist), at_rest, "moving: held");
        twist[0] = 0.03;
        assert!((step(&mut keeper, &twist) - 1.0).abs() < 1e-12);
    }

    /// An axis without a pose measurement holds nothing; when the measurement returns its
    /// target is where the vehicle is then, unless a hold request set it meanwhile.
    /// Without a pose measurement a holding axis keeps pushing with what its integral had
    /// learned once it had held one target for LEARNED_AFTER_S: here the integral sits at its
    /// limit of 10 N, low-passed over 10 s for the last 15 s of 20 (10 (1 - e^-1.5) = 7.8 N).
    /// Learned earlier than that, nothing: the first seconds after a target are its transient.
    #[test]
    fn a_free_axis_keeps_the_disturbance_its_hold_learned() {
        let mut s = settings();
        s.linear_gains = PidGains::new(100.0, 50.0, 0.0);
        let start = |keeper: &mut StationKeeper| {
            keeper.reset(&Pose {
                position: Vector3::new(1.0, 0.0, 0.0),
                orientation: UnitQuaternion::identity(),
            })
        };
        let here = Pose::default();
        let run = |keeper: &mut StationKeeper, ticks: usize| {
            let mut out = HoldOutput::default();
            for _ in 0..ticks {
                out = keeper.update(
                    &s,
                    &Vector6::zeros(),
                    &here,
                    &Vector6::zeros(),
                    0.01,
                    &NO_SATURATION,
                );
            }
            out
        };
        let mut keeper = StationKeeper::default();
        start(&mut keeper);
        run(&mut keeper, 2000);
        keeper.set_pose_free([true, false, false, false, false, false]);
        let free = run(&mut keeper, 1);
        assert!((7.5..8.0).contains(&free.wrench[0]), "{}", free.wrench[0]);
        assert_eq!(
            run(&mut keeper, 100).wrench[0],
            free.wrench[0],
            "held still"
        );
        assert_eq!(keeper.integrals()[0], 10.0, "the integral is kept");

        let mut early = StationKeeper::default();
        start(&mut early);
        run(&mut early, 400);
        early.set_pose_free([true, false, false, false, false, false]);
        assert_eq!(run(&mut early, 1).wrench[0], 0.0);
    }

    #[test]
    fn free_axes_are_taken_afresh_unless_a_request_set_them() {
        let s = settings();
        let mut keeper = StationKeeper::default();
        keeper.reset(&Pose::default());
        let free = [true, true, false, false, false, false];
        keeper.set_pose_free(free);
        let moved = Pose {
            position: Vector3::new(0.7, 0.0, 0.0),
            orientation: UnitQuaternion::identity(),
        };
        let zero = Vector6::zeros();
        let out = keeper.update(&s, &zero, &moved, &zero, 0.01, &NO_SATURATION);
        assert_eq!((out.wrench[0], out.locked[0]), (0.0, false));
        keeper.set_pose_free([false; 6]);
        let out = keeper.update(&s, &zero, &moved, &zero, 0.01, &NO_SATURATION);
        assert!(out.error[0].abs() < 1e-12 && (keeper.target().position.x - 0.7).abs() < 1e-12);

        keeper.set_pose_free(free);
        keeper.update(&s, &zero, &moved, &zero, 0.01, &NO_SATURATION);
        let waypoint = Pose {
            position: Vector3::new(2.0, 0.0, 0.0),
            orientation: UnitQuaternion::identity(),
        };
        keeper.apply(
            &HoldCommand {
                kind: HoldType::Global,
                pose: waypoint,
            },
            &moved,
        );
        keeper.update(&s, &zero, &moved, &zero, 0.01, &NO_SATURATION);
        keeper.set_pose_free([false; 6]);
        let out = keeper.update(&s, &zero, &moved, &zero, 0.01, &NO_SATURATION);
        assert!(
            (out.error[0] - 1.3).abs() < 1e-12,
            "goes to the waypoint: {}",
            out.error
        );
        assert!((out.wrench[0] - 130.0).abs() < 1e-9);
    }

    #[test]
    fn orientation_error_takes_the_shortest_path_and_is_exact_for_large_angles() {
        let mut keeper = StationKeeper::default();
        // Target 170 degrees of yaw away, written with a negative-w quaternion: the error is
        // +170 degrees about body z, not -190.
        let angle = 170f64.to_radians();
        let target = UnitQuaternion::new_unchecked(
            -*UnitQuaternion::from_euler_angles(0.0, 0.0, angle).quaternion(),
        );
        keeper.reset(&Pose {
            position: Vector3::zeros(),
            orientation: target,
        });
        let pose = Pose::default();
        let out = keeper.update(
            &settings(),
            &Vector6::zeros(),
            &pose,
            &Vector6::zeros(),
            0.01,
            &NO_SATURATION,
        );
        assert!((out.error[5] - angle).abs() < 1e-12, "{}", out.error);
        assert!((out.wrench[5] - 10.0 * angle).abs() < 1e-9);
    }

    #[test]
    fn commanded_axis_moves_its_part_of_the_target_with_the_vehicle() {
        let mut keeper = StationKeeper::default();
        keeper.reset(&Pose::default());
        let s = settings();
        // Surging at 0.5 m/s: the vehicle has moved 0.3 m forward and drifted 0.05 m sideways.
        let moved = Pose {
            position: Vector3::new(0.3, 0.05, 0.0),
            orientation: UnitQuaternion::identity(),
        };
        let command = Vector6::new(0.5, 0.0, 0.0, 0.0, 0.0, 0.0);
        let twist = Vector6::new(0.5, 0.0, 0.0, 0.0, 0.0, 0.0);
        let out = keeper.update(&s, &command, &moved, &twist, 0.01, &NO_SATURATION);
        assert_eq!(out.locked, [false, true, true, true, true, true]);
        assert_eq!(out.wrench[0], 0.0);
        assert!(
            (out.wrench[1] + 5.0).abs() < 1e-9,
            "sway pulled back to the line"
        );
        assert!((keeper.target().position - Vector3::new(0.3, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn released_axis_holds_where_the_vehicle_stops_not_where_it_was_released() {
        let mut keeper = StationKeeper::default();
        keeper.reset(&Pose::default());
        let s = settings();
        let pose_at = |x: f64| Pose {
            position: Vector3::new(x, 0.0, 0.0),
            orientation: UnitQuaternion::identity(),
        };
        let surge = |v: f64| Vector6::new(v, 0.0, 0.0, 0.0, 0.0, 0.0);
        keeper.update(
            &s,
            &surge(0.3),
            &pose_at(1.0),
            &surge(0.3),
            0.01,
            &NO_SATURATION,
        );
        // Stick released at x = 1.0 while still moving; the vehicle coasts to 1.2.
        let mut x = 1.0;
        let mut v: f64 = 0.3;
        while v >= 0.02 {
            x += v * 0.01;
            v *= 0.95;
            let out = keeper.update(
                &s,
                &Vector6::zeros(),
                &pose_at(x),
                &surge(v),
                0.01,
                &NO_SATURATION,
            );
            assert_eq!(out.wrench[0], 0.0, "no pull back while settling");
        }
        let out = keeper.update(
            &s,
            &Vector6::zeros(),
            &pose_at(x),
            &surge(0.01),
            0.01,
            &NO_SATURATION,
        );
        assert!(out.locked[0]);
        assert!((keeper.target().position.x - x).abs() < 1e-12);
        assert!(out.wrench[0].abs() < 1e-9);
    }

    #[test]
    fn roll_and_pitch_hold_only_together() {
        let mut keeper = StationKeeper::default();
        keeper.reset(&Pose::default());
        let roll = Vector6::new(0.0, 0.0, 0.0, 0.3, 0.0, 0.0);
        let out = keeper.update(
            &settings(),
            &roll,
            &Pose::default(),
            &Vector6::zeros(),
            0.01,
            &NO_SATURATION,
        );
        assert_eq!(out.locked, [true, true, true, false, false, true]);
    }

    #[test]
    fn hold_commands_rotate_offsets_correctly() {
        // Vehicle at (1, 2, -3), yawed 90 degrees: body +x is world +y.
        let current = yawed(FRAC_PI_2, Vector3::new(1.0, 2.0, -3.0));
        let offset = Pose {
            position: Vector3::new(1.0, 0.0, 0.0),
            orientation: UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
        };
        let target = |kind| HoldCommand { kind, pose: offset }.target(&current);

        let reset = target(HoldType::Reset);
        assert_eq!(reset, current);

        let global = target(HoldType::Global);
        assert_eq!(global, offset);

        // LOCAL: 1 m ahead of the nose = world +y; yaw adds.
        let local = target(HoldType::Local);
        assert!((local.position - Vector3::new(1.0, 3.0, -3.0)).norm() < 1e-12);
        assert!((local.orientation.euler_angles().2 - (FRAC_PI_2 + 0.5)).abs() < 1e-12);

        // RELATIVE: 1 m along world +x regardless of heading.
        let relative = target(HoldType::Relative);
        assert!((relative.position - Vector3::new(2.0, 2.0, -3.0)).norm() < 1e-12);
        assert!((relative.orientation.euler_angles().2 - (FRAC_PI_2 + 0.5)).abs() < 1e-12);

        // LOCAL and RELATIVE orientations differ once the vehicle is tilted: a body-frame pitch
        // offset on a rolled vehicle is not a world-frame one.
        let tilted = Pose {
            position: Vector3::zeros(),
            orientation: UnitQuaternion::from_euler_angles(0.5, 0.0, 0.0),
        };
        let pitch = Pose {
            position: Vector3::zeros(),
            orientation: UnitQuaternion::from_euler_angles(0.0, 0.3, 0.0),
        };
        let local = HoldCommand {
            kind: HoldType::Local,
            pose: pitch,
        }
        .target(&tilted);
        let relative = HoldCommand {
            kind: HoldType::Relative,
            pose: pitch,
        }
        .target(&tilted);
        assert!(
            (local.orientation.quaternion()
                - (tilted.orientation * pitch.orientation).quaternion())
            .norm()
                < 1e-12
        );
        assert!(local.orientation.angle_to(&relative.orientation) > 0.1);
        assert_eq!(HoldType::from_u8(3), Some(HoldType::Relative));
        assert_eq!(HoldType::from_u8(4), None);
    }
}
