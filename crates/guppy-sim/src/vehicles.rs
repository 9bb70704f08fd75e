//! The simulated vehicles shipped with guppy-sim (`config/sim/*.yaml`), built into the crate.

use crate::SimError;
use crate::config::{LoadedSimConfig, parse_sim_str};

/// A built-in simulated vehicle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SimVehicle {
    /// Guppy: 35 kg, 8 T200 at 20 V; real mass, volume and geometry, estimated inertia and
    /// hydrodynamics (`config/sim/guppy.yaml`).
    Guppy,
    /// BlueROV2 Heavy: the published figures of von Benzon et al. 2022 in FLU / ENU, 8 T200 at
    /// 16 V (`config/sim/bluerov2_heavy.yaml`).
    Bluerov2Heavy,
}

impl SimVehicle {
    /// Every built-in vehicle.
    pub const ALL: [SimVehicle; 2] = [SimVehicle::Guppy, SimVehicle::Bluerov2Heavy];

    /// Its name on the command line: `guppy`, `bluerov2-heavy`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Guppy => "guppy",
            Self::Bluerov2Heavy => "bluerov2-heavy",
        }
    }

    /// The vehicle called `name` ([`Self::name`]; `_` accepted for `-`).
    pub fn from_name(name: &str) -> Option<Self> {
        let name = name.replace('_', "-");
        Self::ALL.into_iter().find(|v| v.name() == name)
    }

    /// Path of its file in the repository.
    pub fn file_name(self) -> &'static str {
        match self {
            Self::Guppy => "config/sim/guppy.yaml",
            Self::Bluerov2Heavy => "config/sim/bluerov2_heavy.yaml",
        }
    }

    /// The text of its file, as built into the crate.
    pub fn file_text(self) -> &'static str {
        match self {
            Self::Guppy => include_str!("../../../config/sim/guppy.yaml"),
            Self::Bluerov2Heavy => include_str!("../../../config/sim/bluerov2_heavy.yaml"),
        }
    }

    /// Its configuration, read from the built-in copy of its file.
    pub fn load(self) -> Result<LoadedSimConfig, SimError> {
        parse_sim_str(self.file_text(), self.file_name())
    }
}
