//! The thruster fault detector's vehicle model from a file: a simulated-vehicle file
//! (`config/sim/*.yaml`) or the model file `guppy identify` writes (the same format, node
//! `guppy_sim`), named by the node's `fault_model_file` parameter. Without one the detector
//! uses the params file's figures ([`VehicleModel::from_params`]).
//!
//! What it takes from the file, body FLU about the body origin, SI units: `robot_mass`,
//! `robot_volume`, `water_density` (default 1000), `gravity` (default 9.80665), `inertia` (3 or
//! 9 values: the diagonal is used), `added_mass` and `linear_damping` (6 or 36 values: the
//! diagonal), `quadratic_damping` (6), `center_of_gravity` (must be the body origin, as the
//! controller's motor coefficients are about it), `center_of_buoyancy`, and
//! `thrusters.time_constant_s` (default 0.1 s) as the thrust's spin-up lag. The detector's
//! model is diagonal: off-diagonal terms are left out. Other names in the file are not read.

use std::path::{Path, PathBuf};

use guppy_control::fault::VehicleModel;
use nalgebra::{Matrix6, Vector3, Vector6};

use crate::{ConfigError, ParamMap, ParamValue, read_param_map, read_yaml_file};

/// The node name a simulated-vehicle or model file keeps its parameters under.
pub const MODEL_NODE_NAME: &str = "guppy_sim";

/// Standard gravity (m/s^2), the files' default.
const STANDARD_GRAVITY: f64 = 9.80665;
/// The files' default water density (kg/m^3).
const DEFAULT_DENSITY: f64 = 1000.0;
/// The files' default thruster time constant (s).
const DEFAULT_LAG_S: f64 = 0.1;
/// Largest centre of gravity offset taken as the body origin (m).
const COG_TOLERANCE_M: f64 = 1e-3;

/// Why a fault model file was refused; each names the file and, where it applies, the
/// parameter, its value and the rule.
#[derive(Debug, thiserror::Error)]
pub enum FaultModelError {
    /// The file could not be read or parsed as ROS 2 params YAML.
    #[error("fault_model_file: {0}")]
    Read(#[from] ConfigError),
    /// A required parameter is missing.
    #[error("fault_model_file {}: {name} is missing (a simulated-vehicle or guppy identify model file has it)", path.display())]
    Missing {
        /// The file.
        path: PathBuf,
        /// The parameter.
        name: &'static str,
    },
    /// A parameter has a wrong type, length or value.
    #[error("fault_model_file {}: {name} = {value}: {rule}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The parameter.
        name: &'static str,
        /// Its value as read.
        value: String,
        /// What it must be.
        rule: String,
    },
}

impl FaultModelError {
    /// Whether the input (the file or its contents) is at fault, not the machine.
    pub fn is_input(&self) -> bool {
        match self {
            Self::Read(e) => e.kind().is_input(),
            Self::Missing { .. } | Self::Invalid { .. } => true,
        }
    }
}

/// Reads the fault detector's model from the simulated-vehicle or model file at `path`.
pub fn read_fault_model(path: &Path) -> Result<VehicleModel, FaultModelError> {
    let text = read_yaml_file(path)?;
    let map = read_param_map(&text, MODEL_NODE_NAME, &path.display().to_string())?;
    model_from_map(&map, path)
}

/// The model from a file's parameter map (`path` names the file in errors).
pub fn model_from_map(map: &ParamMap, path: &Path) -> Result<VehicleModel, FaultModelError> {
    let r = Reader { map, path };
    let mass = r.positive("robot_mass", None)?;
    let volume = r.positive("robot_volume", None)?;
    let density = r.positive("water_density", Some(DEFAULT_DENSITY))?;
    let gravity = r.positive("gravity", Some(STANDARD_GRAVITY))?;
    let inertia = r.diagonal("inertia", 3, true)?;
    let added = r.diagonal("added_mass", 6, false)?;
    let linear = r.diagonal("linear_damping", 6, false)?;
    let quadratic = r.diagonal("quadratic_damping", 6, false)?;
    let cog = r.vector3("center_of_gravity")?;
    if cog.amax() > COG_TOLERANCE_M {
        return Err(r.invalid(
            "center_of_gravity",
            format!("{:?}", cog.as_slice()),
            "must be the body origin (within 1 mm): the controller's motor coefficients are \
             about it",
        ));
    }
    let cob = r.vector3("center_of_buoyancy")?;
    let lag = r.not_negative("thrusters.time_constant_s", DEFAULT_LAG_S)?;
    let rigid = Vector6::new(mass, mass, mass, inertia[0], inertia[1], inertia[2]);
    let model = VehicleModel {
        mass_inertia: rigid + Vector6::from_column_slice(&added),
        linear_damping: Vector6::from_column_slice(&linear),
        quadratic_damping: Vector6::from_column_slice(&quadratic),
        drag_effect: Matrix6::identity(),
        mass_kg: mass,
        volume_m3: volume,
        water_density: density,
        gravity,
        center_of_buoyancy: cob,
        thrust_lag_s: lag,
    };
    if !model.is_valid() {
        return Err(r.invalid(
            "the model",
            format!("{:?}", model.mass_inertia.as_slice()),
            "every figure finite, masses and inertias positive, damping and lag not negative",
        ));
    }
    Ok(model)
}

struct Reader<'a> {
    map: &'a ParamMap,
    path: &'a Path,
}

impl Reader<'_> {
    fn invalid(&self, name: &'static str, value: String, rule: &str) -> FaultModelError {
        FaultModelError::Invalid {
            path: self.path.to_owned(),
            name,
            value,
            rule: rule.to_owned(),
        }
    }

    fn value_text(value: &ParamValue) -> String {
        format!("{value:?}")
    }

    fn number(&self, name: &'static str, default: Option<f64>) -> Result<f64, FaultModelError> {
        match self.map.get(name) {
            None => default.ok_or_else(|| FaultModelError::Missing {
                path: self.path.to_owned(),
                name,
            }),
            Some(value) => value
                .as_f64()
                .ok_or_else(|| self.invalid(name, Self::value_text(value), "must be a number")),
        }
    }

    fn positive(&self, name: &'static str, default: Option<f64>) -> Result<f64, FaultModelError> {
        let v = self.number(name, default)?;
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(name, v.to_string(), "must be finite and > 0"))
        }
    }

    fn not_negative(&self, name: &'static str, default: f64) -> Result<f64, FaultModelError> {
        let v = self.number(name, Some(default))?;
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(name, v.to_string(), "must be finite and >= 0"))
        }
    }

    /// A list of `n` values or an `n x n` matrix (row-major), as its diagonal; every value
    /// finite, the diagonal > 0 when `positive`, >= 0 otherwise. Missing: required when
    /// `positive`, zeros otherwise.
    fn diagonal(
        &self,
        name: &'static str,
        n: usize,
        positive: bool,
    ) -> Result<Vec<f64>, FaultModelError> {
        let Some(value) = self.map.get(name) else {
            if positive {
                return Err(FaultModelError::Missing {
                    path: self.path.to_owned(),
                    name,
                });
            }
            return Ok(vec![0.0; n]);
        };
        let rule = format!(
            "must be {n} numbers or a {n} x {n} matrix ({} numbers)",
            n * n
        );
        let list = value
            .as_f64_list()
            .ok_or_else(|| self.invalid(name, Self::value_text(value), &rule))?;
        let diagonal: Vec<f64> = if list.len() == n {
            list.clone()
        } else if list.len() == n * n {
            (0..n).map(|i| list[i * n + i]).collect()
        } else {
            return Err(self.invalid(name, format!("{} numbers", list.len()), &rule));
        };
        let bad = |v: f64| !v.is_finite() || v < 0.0 || (positive && v <= 0.0);
        if list.iter().any(|v| !v.is_finite()) || diagonal.iter().any(|&v| bad(v)) {
            let sign = if positive { "> 0" } else { ">= 0" };
            return Err(self.invalid(
                name,
                format!("{list:?}"),
                &format!("every value finite and the diagonal {sign}"),
            ));
        }
        Ok(diagonal)
    }

    fn vector3(&self, name: &'static str) -> Result<Vector3<f64>, FaultModelError> {
        let Some(value) = self.map.get(name) else {
            return Ok(Vector3::zeros());
        };
        match value.as_f64_list() {
            Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite() && x.abs() <= 10.0) => {
                Ok(Vector3::new(v[0], v[1], v[2]))
            }
            _ => Err(self.invalid(
                name,
                Self::value_text(value),
                "must be 3 finite numbers within 10 m",
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn repo(path: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(path)
    }

    fn parse(text: &str) -> Result<VehicleModel, FaultModelError> {
        let map = read_param_map(text, MODEL_NODE_NAME, "test.yaml").expect("yaml");
        model_from_map(&map, Path::new("test.yaml"))
    }

    #[test]
    fn the_simulated_guppy_gives_its_mass_added_mass_damping_and_lag() {
        let model = read_fault_model(&repo("config/sim/guppy.yaml")).expect("reads");
        assert!((model.mass_inertia[0] - (35.0 + 18.81)).abs() < 1e-9);
        assert!((model.mass_inertia[3] - (0.3898 + 1.152)).abs() < 1e-9);
        assert_eq!(model.linear_damping[2], 67.99);
        assert_eq!(model.quadratic_damping[0], 290.5);
        assert_eq!(model.center_of_buoyancy, Vector3::new(0.0, 0.0, 0.08));
        assert_eq!(model.thrust_lag_s, 0.1);
        assert_eq!(model.volume_m3, 0.03963);
        assert!(read_fault_model(&repo("config/sim/bluerov2_heavy.yaml")).is_ok());
    }

    #[test]
    fn full_matrices_give_their_diagonals() {
        let model = parse(
            "guppy_sim:\n  ros__parameters:\n    robot_mass: 10.0\n    robot_volume: 0.01\n    \
             inertia: [1.0, 0.1, 0.0, 0.1, 2.0, 0.0, 0.0, 0.0, 3.0]\n",
        )
        .expect("valid");
        assert_eq!(&model.mass_inertia.as_slice()[3..], &[1.0, 2.0, 3.0]);
        assert_eq!(model.linear_damping, Vector6::zeros());
        assert_eq!(model.gravity, STANDARD_GRAVITY);
    }

    #[test]
    fn bad_files_are_refused_naming_what_is_wrong() {
        let missing = read_fault_model(Path::new("/nonexistent/model.yaml")).expect_err("no file");
        assert!(
            missing.to_string().contains("/nonexistent/model.yaml"),
            "{missing}"
        );
        let head = "guppy_sim:\n  ros__parameters:\n";
        let cases = [
            (
                "    robot_volume: 0.01\n    inertia: [1, 1, 1]\n",
                "robot_mass is missing",
            ),
            (
                "    robot_mass: 10.0\n    robot_volume: 0.01\n",
                "inertia is missing",
            ),
            (
                "    robot_mass: -1.0\n    robot_volume: 0.01\n    inertia: [1, 1, 1]\n",
                "robot_mass = -1",
            ),
            (
                "    robot_mass: 10.0\n    robot_volume: 0.01\n    inertia: [1, 1]\n",
                "inertia = 2 numbers",
            ),
            (
                "    robot_mass: 10.0\n    robot_volume: 0.01\n    inertia: [1, 1, 1]\n    \
                 linear_damping: [1, 1, -1, 0, 0, 0]\n",
                "linear_damping",
            ),
            (
                "    robot_mass: 10.0\n    robot_volume: 0.01\n    inertia: [1, 1, 1]\n    \
                 center_of_gravity: [0.0, 0.0, 0.05]\n",
                "body origin",
            ),
            (
                "    robot_mass: 10.0\n    robot_volume: 0.01\n    inertia: [1, 1, 1]\n    \
                 thrusters:\n      time_constant_s: -0.1\n",
                "thrusters.time_constant_s",
            ),
            (
                "    robot_mass: \"heavy\"\n    robot_volume: 0.01\n    inertia: [1, 1, 1]\n",
                "must be a number",
            ),
        ];
        for (body, expected) in cases {
            let error = parse(&format!("{head}{body}")).expect_err(expected);
            assert!(error.is_input());
            let text = error.to_string();
            assert!(text.contains(expected), "{text} lacks {expected}");
            assert!(text.contains("test.yaml"), "{text}");
        }
        let other_node = read_param_map(
            "control_chassis:\n  ros__parameters:\n    robot_mass: 1.0\n",
            MODEL_NODE_NAME,
            "test.yaml",
        );
        if let Ok(map) = other_node {
            assert!(model_from_map(&map, Path::new("test.yaml")).is_err());
        }
    }
}
