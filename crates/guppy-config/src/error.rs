//! [`ConfigError`]: why a params file could not be used.

use std::io;
use std::path::PathBuf;

use crate::ParamReadError;
use crate::param_map::ParamReadErrorKind;

/// A params file that cannot be used. Every message starts with the file (or source) name.
///
/// The underlying I/O and parameter errors are part of the message (not a separate `source()`),
/// so that printing the error chain does not repeat them.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read params file {}: {error}", path.display())]
    Read {
        /// The path given.
        path: PathBuf,
        /// The operating system's error.
        error: io::Error,
    },

    /// The file is larger than the cap.
    #[error(
        "{source_name}: the file is larger than {limit} bytes: a params file is a few kilobytes"
    )]
    TooLarge {
        /// File or source name.
        source_name: String,
        /// The cap, bytes.
        limit: usize,
    },

    /// The file is not UTF-8.
    #[error("{source_name}:{line}: the file is not valid UTF-8")]
    InvalidUtf8 {
        /// File or source name.
        source_name: String,
        /// Line of the first invalid byte, 1-based.
        line: usize,
    },

    /// A control character (NUL, escape, ...) other than tab, newline or carriage return.
    #[error(
        "{source_name}:{line}:{column}: control character U+{code:04X} in the file: remove it \
         (only tab, newline and carriage return are allowed)"
    )]
    ControlCharacter {
        /// File or source name.
        source_name: String,
        /// Line, 1-based.
        line: usize,
        /// Column in characters, 1-based.
        column: usize,
        /// The character's code point.
        code: u32,
    },

    /// Aliases would expand the document beyond the node or byte budget.
    #[error(
        "{source_name}:{line}: aliases expand the document beyond {limit} {unit}: refusing it \
         (write the values out, or use fewer nested aliases)"
    )]
    AliasExpansion {
        /// File or source name.
        source_name: String,
        /// Line where the budget ran out, 1-based.
        line: usize,
        /// The budget, in `unit`.
        limit: usize,
        /// `nodes` or `bytes` (of scalar text).
        unit: &'static str,
    },

    /// Lists and maps nest deeper than the limit.
    #[error("{source_name}:{line}: lists and maps nest deeper than {limit} levels")]
    TooDeep {
        /// File or source name.
        source_name: String,
        /// Line, 1-based.
        line: usize,
        /// The limit, levels.
        limit: usize,
    },

    /// The text is not valid YAML.
    #[error("{source_name}:{line}:{column}: YAML syntax error: {message}")]
    Syntax {
        /// File or source name.
        source_name: String,
        /// Line, 1-based.
        line: usize,
        /// Column, 1-based.
        column: usize,
        /// The parser's description.
        message: String,
    },

    /// The file holds more than one YAML document.
    #[error("{source_name}: the file holds {count} YAML documents: a params file holds one")]
    MultipleDocuments {
        /// File or source name.
        source_name: String,
        /// Number of documents.
        count: usize,
    },

    /// Something that must be a YAML map is not.
    #[error("{source_name}: {what} must be a map, found {found}")]
    NotAMap {
        /// File or source name.
        source_name: String,
        /// What it is (e.g. `the top level (node name: ros__parameters)`).
        what: String,
        /// What was found instead.
        found: &'static str,
    },

    /// No top-level key names the node (and there is no `/**`).
    #[error(
        "{source_name}: no parameters for node {node_name}: the top-level keys are [{}] \
         (expected {node_name}, /{node_name}, /<namespace>/{node_name} or /**)",
        keys.join(", "),
        node_name = node_name.trim_start_matches('/')
    )]
    NodeNotFound {
        /// File or source name.
        source_name: String,
        /// The node name asked for.
        node_name: String,
        /// The top-level keys in the file.
        keys: Vec<String>,
    },

    /// Several keys name the node equally specifically.
    #[error(
        "{source_name}: the keys [{}] all name node {node_name} equally: keep one, or ask for \
         the node by its full name /<namespace>/<name>",
        keys.join(", ")
    )]
    AmbiguousNode {
        /// File or source name.
        source_name: String,
        /// The node name asked for.
        node_name: String,
        /// The competing keys.
        keys: Vec<String>,
    },

    /// A node entry has no `ros__parameters` map.
    #[error(
        "{source_name}: {node_key} has no ros__parameters: its keys are [{}] (a node's \
         parameters go under <node>: ros__parameters:)",
        keys.join(", ")
    )]
    MissingRosParameters {
        /// File or source name.
        source_name: String,
        /// The node key.
        node_key: String,
        /// The keys under it.
        keys: Vec<String>,
    },

    /// A map key is not a string.
    #[error("{source_name}: under {parent}, the key {key} is not a string: names must be strings")]
    InvalidKey {
        /// File or source name.
        source_name: String,
        /// Where the key is.
        parent: String,
        /// The key as written.
        key: String,
    },

    /// A value that has no ROS 2 parameter type.
    #[error("{source_name}: parameter {parameter} has an unsupported value: {reason}")]
    UnsupportedValue {
        /// File or source name.
        source_name: String,
        /// Parameter name (dotted when nested).
        parameter: String,
        /// What is wrong and what is supported.
        reason: String,
    },

    /// The same parameter is given twice (a nested map and a dotted name).
    #[error(
        "{source_name}: parameter {parameter} is given twice (nested maps and dotted names \
         both spell it): give it once"
    )]
    DuplicateParameter {
        /// File or source name.
        source_name: String,
        /// Parameter name.
        parameter: String,
    },

    /// The parameters were read but are not valid.
    #[error("{source_name}: {error}")]
    Params {
        /// File or source name.
        source_name: String,
        /// Which parameter broke which rule.
        error: ParamReadError,
    },
}

/// What kind of [`ConfigError`]: what callers branch on (every kind is the input's fault).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigErrorKind {
    /// The file could not be read.
    Read,
    /// The text is refused before parsing: too large, not UTF-8, a control character.
    Text,
    /// The YAML is refused: syntax, aliases, nesting, documents, maps, keys, values.
    Yaml,
    /// No (or no single) entry for the node, or no `ros__parameters` under it.
    Node,
    /// The parameters were read but are not valid.
    Params(ParamReadErrorKind),
}

impl ConfigErrorKind {
    /// Whether the caller's input is at fault: always (a path, a file's content).
    pub fn is_input(self) -> bool {
        true
    }
}

impl ConfigError {
    /// Its kind.
    pub fn kind(&self) -> ConfigErrorKind {
        match self {
            Self::Read { .. } => ConfigErrorKind::Read,
            Self::TooLarge { .. } | Self::InvalidUtf8 { .. } | Self::ControlCharacter { .. } => {
                ConfigErrorKind::Text
            }
            Self::AliasExpansion { .. }
            | Self::TooDeep { .. }
            | Self::Syntax { .. }
            | Self::MultipleDocuments { .. }
            | Self::NotAMap { .. }
            | Self::InvalidKey { .. }
            | Self::UnsupportedValue { .. }
            | Self::DuplicateParameter { .. } => ConfigErrorKind::Yaml,
            Self::NodeNotFound { .. }
            | Self::AmbiguousNode { .. }
            | Self::MissingRosParameters { .. } => ConfigErrorKind::Node,
            Self::Params { error, .. } => ConfigErrorKind::Params(error.kind()),
        }
    }
}
