//! What an identification left uncertain, and the robustness set it makes.
//!
//! `guppy identify` writes each figure's value and 1-sigma beside the model file
//! ([`uncertainty_path`]: `MODEL.uncertainty.json`); [`Uncertainty::spread`] turns them into
//! the [`Spread`] `guppy tune` draws its models from. Each group of figures gets a range of
//! +-2 sigma, relative to its value, taken over the group's fitted figures (the widest), kept
//! between a floor (a model is never taken as known better than that) and the robustness set's
//! default range (the project's ceiling on what a file gets wrong):
//!
//! | group | from the figures | floor (half-width) |
//! |---|---|---|
//! | mass and volume | `mass_u`, `mass_v`, `mass_w` | 5 % |
//! | rigid-body inertia | `inertia_p`, `inertia_q`, `inertia_r` | 10 % |
//! | damping | `linear_damping_*`, `quadratic_damping_*` | 15 % |
//! | centre of buoyancy height | `center_of_buoyancy_z` | 5 mm |
//!
//! A group with no fitted figure (the prior kept) keeps the default range. Three figures a pool
//! test never pins down keep the default range whatever the recording says: the thruster lag
//! (close to the odometry's period), the added mass (the excitation's accelerations are small
//! against the drag) and the current (a pool has none, the sea does). The odometry latency is
//! not identified and keeps the default too.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Range, Spread};

/// One figure as written beside the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FigureUncertainty {
    /// Its name (`mass_u`, `inertia_r`, `linear_damping_w`, ...).
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// The value in the model.
    pub value: f64,
    /// Its 1-sigma uncertainty, in the unit (0 when the prior was kept).
    pub sigma: f64,
    /// Fitted to the recording (false: the prior's value kept).
    pub fitted: bool,
}

/// Every figure of an identified model with its 1-sigma.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    /// The figures.
    pub figures: Vec<FigureUncertainty>,
}

/// Why an uncertainty file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum UncertaintyError {
    /// It could not be read.
    #[error("cannot read {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// It is not the JSON `guppy identify` writes.
    #[error("{path}: not an uncertainty file")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The JSON error.
        #[source]
        source: serde_json::Error,
    },
    /// A figure's value or sigma is not a finite number, or the sigma is negative.
    #[error("{path}: figure {name}: {what} {value} must be finite{rule}")]
    Figure {
        /// The file.
        path: PathBuf,
        /// The figure.
        name: String,
        /// "value" or "sigma".
        what: &'static str,
        /// What was there.
        value: f64,
        /// The rest of the rule (", at least 0" for a sigma).
        rule: &'static str,
    },
}

/// Where the uncertainty of `model` is written: beside it, `MODEL.uncertainty.json`
/// (`guppy-pool.yaml` gives `guppy-pool.uncertainty.json`).
pub fn uncertainty_path(model: &Path) -> PathBuf {
    model.with_extension("uncertainty.json")
}

/// Relative floors (half-widths of a +-range) and the CoB floor (m).
const MASS_FLOOR: f64 = 0.05;
const INERTIA_FLOOR: f64 = 0.10;
const DAMPING_FLOOR: f64 = 0.15;
const COB_FLOOR_M: f64 = 0.005;

impl Uncertainty {
    /// Reads and checks `path`.
    pub fn read(path: &Path) -> Result<Self, UncertaintyError> {
        let text = std::fs::read_to_string(path).map_err(|source| UncertaintyError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let parsed: Self =
            serde_json::from_str(&text).map_err(|source| UncertaintyError::Parse {
                path: path.to_path_buf(),
                source,
            })?;
        parsed.check(path)?;
        Ok(parsed)
    }

    fn check(&self, path: &Path) -> Result<(), UncertaintyError> {
        for f in &self.figures {
            let bad = |what, value, rule| UncertaintyError::Figure {
                path: path.to_path_buf(),
                name: f.name.clone(),
                what,
                value,
                rule,
            };
            if !f.value.is_finite() {
                return Err(bad("value", f.value, ""));
            }
            if !(f.sigma.is_finite() && f.sigma >= 0.0) {
                return Err(bad("sigma", f.sigma, ", at least 0"));
            }
        }
        Ok(())
    }

    /// The widest 2-sigma relative to its value over the fitted figures named by `names`;
    /// `None` if none of them was fitted (or every value is zero).
    fn relative_two_sigma(&self, names: impl Fn(&str) -> bool) -> Option<f64> {
        self.figures
            .iter()
            .filter(|f| f.fitted && names(&f.name) && f.value != 0.0)
            .map(|f| 2.0 * f.sigma / f.value.abs())
            .reduce(f64::max)
    }

    /// The robustness set these figures leave (see the module documentation).
    pub fn spread(&self) -> Spread {
        let default = Spread::default();
        let scale = |names: &dyn Fn(&str) -> bool, floor: f64, default: Range| {
            self.relative_two_sigma(names)
                .map_or(default, |half| scale_range(half.max(floor), default))
        };
        let cob = self
            .figures
            .iter()
            .find(|f| f.fitted && f.name == "center_of_buoyancy_z")
            .map_or(default.cob_height_offset_m, |f| {
                let half = (2.0 * f.sigma)
                    .max(COB_FLOOR_M)
                    .min(default.cob_height_offset_m.high);
                Range {
                    low: -half,
                    high: half,
                }
            });
        Spread {
            mass_scale: scale(
                &|n| ["mass_u", "mass_v", "mass_w"].contains(&n),
                MASS_FLOOR,
                default.mass_scale,
            ),
            inertia_scale: scale(
                &|n| ["inertia_p", "inertia_q", "inertia_r"].contains(&n),
                INERTIA_FLOOR,
                default.inertia_scale,
            ),
            damping_scale: scale(
                &|n| n.starts_with("linear_damping_") || n.starts_with("quadratic_damping_"),
                DAMPING_FLOOR,
                default.damping_scale,
            ),
            cob_height_offset_m: cob,
            ..default
        }
    }
}

/// `[1 / (1 + half), 1 + half]` (a factor, as likely low as high on the log scale the set
/// draws it on), within `ceiling`.
fn scale_range(half: f64, ceiling: Range) -> Range {
    Range {
        low: (1.0 / (1.0 + half)).max(ceiling.low),
        high: (1.0 + half).min(ceiling.high),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure(name: &str, value: f64, sigma: f64, fitted: bool) -> FigureUncertainty {
        FigureUncertainty {
            name: name.to_owned(),
            unit: "x".to_owned(),
            value,
            sigma,
            fitted,
        }
    }

    #[test]
    fn fitted_groups_narrow_to_their_sigma_within_floor_and_default() {
        let u = Uncertainty {
            figures: vec![
                // Mass: 2 sigma of 2 % and 8 %: the widest, 8 %.
                figure("mass_u", 50.0, 0.5, true),
                figure("mass_v", 50.0, 2.0, true),
                // Inertia: 2 sigma of 1 %: the 10 % floor.
                figure("inertia_p", 2.0, 0.01, true),
                // Damping: 2 sigma of 400 %: the default range.
                figure("linear_damping_u", 10.0, 20.0, true),
                figure("center_of_buoyancy_z", 0.01, 0.001, true),
                figure("thruster_time_constant", 0.1, 0.001, true),
            ],
        };
        let s = u.spread();
        let d = Spread::default();
        assert!((s.mass_scale.high - 1.08).abs() < 1e-12);
        assert!((s.mass_scale.low - 1.0 / 1.08).abs() < 1e-12);
        assert!((s.inertia_scale.high - 1.1).abs() < 1e-12);
        assert_eq!(s.damping_scale, d.damping_scale);
        assert_eq!(
            s.cob_height_offset_m,
            Range {
                low: -0.005,
                high: 0.005
            }
        );
        // Never pinned down by a pool test: the default whatever the recording says.
        assert_eq!(s.thruster_lag_s, d.thruster_lag_s);
        assert_eq!(s.added_mass_scale, d.added_mass_scale);
        assert_eq!(s.current_m_s, d.current_m_s);
        assert_eq!(s.odometry_latency_s, d.odometry_latency_s);
    }

    #[test]
    fn a_group_with_only_prior_figures_keeps_the_default() {
        let u = Uncertainty {
            figures: vec![figure("inertia_p", 2.0, 0.0, false)],
        };
        assert_eq!(u.spread(), Spread::default());
    }

    #[test]
    fn a_file_that_is_not_one_or_has_a_bad_sigma_is_a_named_error() {
        let dir = std::env::temp_dir().join(format!("guppy-uncertainty-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("m.uncertainty.json");
        std::fs::write(&path, "{\"figures\": 3}").expect("write");
        assert!(matches!(
            Uncertainty::read(&path),
            Err(UncertaintyError::Parse { .. })
        ));
        let bad = r#"{"figures": [{"name": "mass_u", "unit": "kg", "value": 1.0,
            "sigma": -1.0, "fitted": true}]}"#;
        std::fs::write(&path, bad).expect("write");
        let error = Uncertainty::read(&path).expect_err("negative sigma");
        assert!(error.to_string().contains("mass_u"), "{error}");
        assert!(error.to_string().contains("sigma -1"), "{error}");
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(
            uncertainty_path(Path::new("a/guppy-pool.yaml")),
            Path::new("a/guppy-pool.uncertainty.json")
        );
    }
}
