//! The shape of a parameter table: one [`Spec`] per parameter (name, type, unit, default,
//! limits or rule, runtime-settable or not, description) with the accessors of the struct
//! field it fills. The controller's table is [`super::table::CONTROLLER`]; the node's own
//! parameters use the same shape for its struct.
//!
//! A table knows no file format: the configuration crate reads a ROS 2 parameter map through
//! it and writes one back, the node serves its descriptors, the docs tables are generated from
//! it. Validation of the values it holds is here ([`Spec::check`]).

use std::fmt::Write as _;

use super::ParamError;

/// Where a number must lie. Bounds are inclusive unless `min_exclusive`; NaN lies nowhere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Smallest value (`-inf`: none).
    pub min: f64,
    /// Whether `min` itself is refused (`> min` rather than `>= min`).
    pub min_exclusive: bool,
    /// Largest value (`inf`: none).
    pub max: f64,
    /// Whether 0 is accepted besides `[min, max]` (0 = off).
    pub zero_is_off: bool,
}

impl Limits {
    /// Any finite number.
    pub const ANY: Self = Self::between(f64::NEG_INFINITY, f64::INFINITY);
    /// `>= 0`, no upper limit.
    pub const NON_NEGATIVE: Self = Self::between(0.0, f64::INFINITY);

    /// `[min, max]`.
    pub const fn between(min: f64, max: f64) -> Self {
        Self {
            min,
            min_exclusive: false,
            max,
            zero_is_off: false,
        }
    }

    /// `(0, max]`.
    pub const fn positive_up_to(max: f64) -> Self {
        Self {
            min: 0.0,
            min_exclusive: true,
            max,
            zero_is_off: false,
        }
    }

    /// `|value| <= max`.
    pub const fn magnitude(max: f64) -> Self {
        Self::between(-max, max)
    }

    /// These limits, with 0 also accepted (meaning off).
    pub const fn or_zero(self) -> Self {
        Self {
            zero_is_off: true,
            ..self
        }
    }

    /// Whether `value` lies within (NaN never does).
    pub fn contains(&self, value: f64) -> bool {
        let above_min = if self.min_exclusive {
            value > self.min
        } else {
            value >= self.min
        };
        (above_min && value <= self.max) || (self.zero_is_off && value == 0.0)
    }

    /// The limits in words, with `unit`: `in [0, 10000] kg`, `>= 0`, `> 0 and at most 3600 s`.
    /// A unit with a comma (one per group of entries) is left out.
    pub fn describe(&self, unit: &str) -> String {
        let unit = unit_suffix(unit);
        let (low, high) = (self.min.is_finite(), self.max.is_finite());
        let range = match (low, high, self.min_exclusive) {
            (false, false, _) => "any finite number".to_owned(),
            (true, false, false) => format!(">= {}{unit}", self.min),
            (true, false, true) => format!("> {}{unit}", self.min),
            (false, true, _) => format!("at most {}{unit}", self.max),
            (true, true, true) => format!("> {} and at most {}{unit}", self.min, self.max),
            (true, true, false) if self.min == -self.max => {
                format!("at most {}{unit} in magnitude", self.max)
            }
            (true, true, false) => format!("in [{}, {}]{unit}", self.min, self.max),
        };
        if self.zero_is_off {
            format!("0 (off) or {range}")
        } else {
            range
        }
    }
}

/// How many entries a list parameter has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    /// Exactly this many, laid out as described.
    Fixed(usize, &'static str),
    /// This many per motor (N motors), laid out as described.
    PerMotor(usize, &'static str),
}

impl Length {
    /// The number of entries with `motors` motors.
    pub fn entries(&self, motors: usize) -> usize {
        match *self {
            Self::Fixed(count, _) => count,
            Self::PerMotor(per_motor, _) => per_motor * motors,
        }
    }

    /// The layout in words.
    pub fn layout(&self) -> &'static str {
        match *self {
            Self::Fixed(_, layout) | Self::PerMotor(_, layout) => layout,
        }
    }
}

/// A parameter's ROS 2 type, its default and the accessors of the field of `S` it fills.
///
/// Getters return the params-file value; setters take one that passed the type and length
/// checks (values are judged by [`Spec::check`] on the whole struct afterwards).
pub enum Value<S: 'static> {
    /// A `double`.
    Real {
        /// The field's value.
        get: fn(&S) -> f64,
        /// Sets the field.
        set: fn(&mut S, f64),
        /// Value when not set.
        default: f64,
        /// Where it must lie.
        limits: Limits,
    },
    /// An `integer`, `min..=max`.
    Integer {
        /// The field's value.
        get: fn(&S) -> i64,
        /// Sets the field (called with a value in range only).
        set: fn(&mut S, i64),
        /// Value when not set.
        default: i64,
        /// Smallest value.
        min: i64,
        /// Largest value.
        max: i64,
    },
    /// A `double_array`, each entry within `limits`.
    Reals {
        /// The list, `None` when this parameter is not how the field is written (the motor
        /// geometry is written as `motor_positions` or as `motor_coefficients`).
        get: fn(&S) -> Option<Vec<f64>>,
        /// Sets the field from a list of the right length.
        set: fn(&mut S, &[f64]),
        /// Its length.
        length: Length,
        /// Value when not set; `None`: required.
        default: Option<&'static [f64]>,
        /// Where each entry must lie.
        limits: Limits,
    },
    /// A `string`, one of `choices` (any case); with `by_index` an `integer` index into
    /// `choices` is accepted too.
    Choice {
        /// The field's value, one of `choices`.
        get: fn(&S) -> &'static str,
        /// Sets the field from one of `choices` (any case); false if it is none of them.
        set: fn(&mut S, &str) -> bool,
        /// Value when not set.
        default: &'static str,
        /// The accepted names.
        choices: &'static [&'static str],
        /// Whether an index into `choices` is accepted.
        by_index: bool,
    },
    /// A non-empty `string` without white space.
    Text {
        /// The field's value.
        get: fn(&S) -> String,
        /// Sets the field.
        set: fn(&mut S, String),
        /// Value when not set.
        default: &'static str,
    },
    /// An `integer_array` of motor indices (0 to N-1).
    MotorIndices {
        /// The field's value.
        get: fn(&S) -> Vec<usize>,
        /// Sets the field.
        set: fn(&mut S, Vec<usize>),
    },
}

/// A rule on a parameter beyond its own limits (it depends on other parameters, or on the
/// entries' positions in the list), checked after the parameter's limits.
pub struct Rule<S: 'static> {
    /// The rule in words, for the docs.
    pub text: &'static str,
    /// The check; the error names the parameter, the value and the rule.
    pub check: fn(&S) -> Result<(), ParamError>,
}

/// One parameter, declared once.
pub struct Spec<S: 'static> {
    /// Name, as the params file and `ros2 param` spell it.
    pub name: &'static str,
    /// Unit of the value (or of each entry), `""` for a pure number.
    pub unit: &'static str,
    /// Whether `ros2 param set` may change it while the node runs.
    pub runtime: bool,
    /// One line: what it is.
    pub description: &'static str,
    /// Why the limits are what they are, or what 0 means: ends every limit error.
    pub why: &'static str,
    /// Type, default, limits and field.
    pub value: Value<S>,
    /// A further rule, checked after the limits.
    pub rule: Option<Rule<S>>,
}

impl<S> Spec<S> {
    /// The ROS 2 type: `double`, `double_array` (with its length), `integer`, `string`, ...
    pub fn type_name(&self) -> String {
        match &self.value {
            Value::Real { .. } => "double".to_owned(),
            Value::Integer { .. } => "integer".to_owned(),
            Value::Reals { length, .. } => match length {
                Length::Fixed(count, _) => format!("double_array[{count}]"),
                Length::PerMotor(1, _) => "double_array[N]".to_owned(),
                Length::PerMotor(per, _) => format!("double_array[{per}N]"),
            },
            Value::Choice { .. } | Value::Text { .. } => "string".to_owned(),
            Value::MotorIndices { .. } => "integer_array".to_owned(),
        }
    }

    /// The default in words: `0.1`, `[1, 0, 0]`, `zeros`, `identity`, `required`.
    pub fn default_text(&self) -> String {
        match &self.value {
            Value::Real { default, .. } => format!("{default}"),
            Value::Integer { default, .. } => format!("{default}"),
            Value::Reals { default: None, .. } => "required".to_owned(),
            Value::Reals {
                default: Some(values),
                ..
            } => list_text(values),
            Value::Choice { default, .. } | Value::Text { default, .. } => format!("`{default}`"),
            Value::MotorIndices { .. } => "[]".to_owned(),
        }
    }

    /// The rule in words: the limits, and the further rule if any.
    pub fn rule_text(&self) -> String {
        let mut text = match &self.value {
            Value::Real { limits, .. } => limits.describe(self.unit),
            Value::Reals { limits, .. } => {
                let each = limits.describe(self.unit);
                if *limits == Limits::ANY {
                    "finite".to_owned()
                } else {
                    format!("each {each}")
                }
            }
            Value::Integer { min, max, .. } => format!("{min} to {max}"),
            Value::Choice {
                choices, by_index, ..
            } => {
                let names = match choices.split_last() {
                    Some((last, [])) => (*last).to_owned(),
                    Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
                    None => String::new(),
                };
                if *by_index && !choices.is_empty() {
                    format!("{names} (or its index 0 to {})", choices.len() - 1)
                } else {
                    names
                }
            }
            Value::Text { .. } => "non-empty, no spaces".to_owned(),
            Value::MotorIndices { .. } => "each 0 to N-1".to_owned(),
        };
        if let Some(rule) = &self.rule {
            let _ = write!(text, "; {}", rule.text);
        }
        text
    }

    /// Checks the field's value in `params`: finite, within its limits, then the further rule.
    pub fn check(&self, params: &S) -> Result<(), ParamError> {
        match &self.value {
            Value::Real { get, limits, .. } => self.check_number(None, get(params), limits)?,
            Value::Reals { get, limits, .. } => {
                for (index, value) in get(params).unwrap_or_default().into_iter().enumerate() {
                    self.check_number(Some(index), value, limits)?;
                }
            }
            Value::Integer { get, min, max, .. } => {
                self.check_integer(get(params), *min, *max)?;
            }
            Value::Choice { .. } | Value::Text { .. } | Value::MotorIndices { .. } => {}
        }
        match &self.rule {
            Some(rule) => (rule.check)(params),
            None => Ok(()),
        }
    }

    /// Error unless `value` (entry `index` of a list) is finite and within `limits`.
    pub fn check_number(
        &self,
        index: Option<usize>,
        value: f64,
        limits: &Limits,
    ) -> Result<(), ParamError> {
        if !value.is_finite() {
            return Err(ParamError::NonFinite {
                name: self.name.to_owned(),
                index,
                value,
            });
        }
        if limits.contains(value) {
            return Ok(());
        }
        let rule = format!("must be {}: {}", limits.describe(self.unit), self.why);
        if value < 0.0 && limits.min == 0.0 {
            return Err(ParamError::Negative {
                name: self.name,
                index,
                value,
                rule,
            });
        }
        Err(ParamError::OutOfLimits {
            name: self.name,
            index,
            value,
            rule,
        })
    }

    /// `value` if it is `min..=max`, else the error naming this parameter.
    pub fn check_integer(&self, value: i64, min: i64, max: i64) -> Result<i64, ParamError> {
        if (min..=max).contains(&value) {
            return Ok(value);
        }
        Err(ParamError::OutOfRange {
            name: self.name,
            value,
            rule: format!(
                "must be {min} to {max}{}: {}",
                unit_suffix(self.unit),
                self.why
            ),
        })
    }

    /// Sets the field to its default (required lists and motor indices are left alone).
    pub fn reset(&self, params: &mut S) {
        match &self.value {
            Value::Real { set, default, .. } => set(params, *default),
            Value::Integer { set, default, .. } => set(params, *default),
            Value::Reals {
                set,
                default: Some(values),
                ..
            } => set(params, values),
            Value::Choice { set, default, .. } => {
                set(params, default);
            }
            Value::Text { set, default, .. } => set(params, (*default).to_owned()),
            Value::Reals { default: None, .. } | Value::MotorIndices { .. } => {}
        }
    }
}

fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() || unit.contains(',') {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// `zeros`, `ones`, `identity` (36 entries), or the list written out.
fn list_text(values: &[f64]) -> String {
    let identity = values.len() == 36
        && values
            .iter()
            .enumerate()
            .all(|(k, &v)| v == if k % 7 == 0 { 1.0 } else { 0.0 });
    if identity {
        return "identity".to_owned();
    }
    if values.len() > 3 {
        if values.iter().all(|&v| v == 0.0) {
            return "zeros".to_owned();
        }
        if values.iter().all(|&v| v == values[0]) {
            return format!("all {}", values[0]);
        }
    }
    let items: Vec<String> = values.iter().map(|v| format!("{v}")).collect();
    format!("[{}]", items.join(", "))
}

/// Names of a table's parameters, in table order (a const fn, so that the known-name list is
/// an array built at compile time).
pub const fn names_of<S, const N: usize>(table: &[Spec<S>]) -> [&'static str; N] {
    let mut names = [""; N];
    let mut index = 0;
    while index < N {
        names[index] = table[index].name;
        index += 1;
    }
    names
}

/// Declares a parameter table: for each entry `CONST = "name" { fields }`, a name constant
/// `names::CONST` documented with the entry's description, and the entry in `$table`.
#[macro_export]
macro_rules! parameter_table {
    (
        $(#[$table_doc:meta])*
        pub const $table:ident: [Spec<$struct:ty>];
        $(
            $konst:ident = $name:literal {
                description: $description:literal,
                $($field:ident: $value:expr),* $(,)?
            }
        ),* $(,)?
    ) => {
        /// Parameter names, exactly as the params file and `ros2 param` spell them.
        pub mod names {
            $(
                #[doc = $description]
                pub const $konst: &str = $name;
            )*
        }

        $(#[$table_doc])*
        pub const $table: &[$crate::params::spec::Spec<$struct>] = &[
            $(
                $crate::params::spec::Spec {
                    name: $name,
                    description: $description,
                    $($field: $value),*
                }
            ),*
        ];
    };
}
