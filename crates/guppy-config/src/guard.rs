//! The checks every YAML file the project reads passes before it is parsed: a size cap, UTF-8,
//! no control characters, and a bound on what aliases and nesting can make the parser build.
//!
//! ## Aliases
//! Anchors and aliases (`&name`, `*name`) are allowed, because they are ordinary YAML and a
//! user may share a list between two nodes, but the document as it would be expanded may hold
//! at most [`MAX_EXPANDED_NODES`] nodes (scalars, lists and maps, each alias counted as
//! the size of what it names) and at most [`MAX_EXPANDED_BYTES`] bytes of scalar text (an
//! alias counted as the text of what it names: a 600 KB scalar repeated by a hundred aliases
//! is 60 MB, not a hundred nodes). A "billion laughs" file of nested aliases, or of a few
//! aliases of a long scalar, is therefore refused from the parser's event stream, before any
//! of it is expanded; what the loader builds from an accepted file is bounded by the two
//! figures (about 100 bytes a node, plus the text). The project's own files use no aliases and
//! hold a few hundred nodes and a few kilobytes of text.

use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::Path;

use yaml_rust2::parser::{Event, Parser};

use crate::ConfigError;

/// The largest YAML file accepted, bytes (1 MiB: the project's files are a few kilobytes).
pub const MAX_FILE_BYTES: usize = 1 << 20;
/// The most nodes a document may hold once its aliases are expanded.
pub const MAX_EXPANDED_NODES: usize = 100_000;
/// The most bytes of scalar text a document may hold once its aliases are expanded (8 MiB:
/// eight times the largest file).
pub const MAX_EXPANDED_BYTES: usize = 8 << 20;
/// The deepest nesting of lists and maps accepted (a params file nests three or four deep).
pub const MAX_DEPTH: usize = 64;

/// Reads the YAML file at `path` as text, refusing a file over [`MAX_FILE_BYTES`], invalid
/// UTF-8 and control characters (see [`check_text`]), each with the line it is on.
pub fn read_yaml_file(path: &Path) -> Result<String, ConfigError> {
    let read_error = |error| ConfigError::Read {
        path: path.to_owned(),
        error,
    };
    let file = File::open(path).map_err(read_error)?;
    let mut bytes = Vec::new();
    // One byte over the cap is enough to know the file is too large, whatever its real size.
    file.take(MAX_FILE_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(read_error)?;
    let source_name = path.display().to_string();
    if bytes.len() > MAX_FILE_BYTES {
        return Err(too_large(&source_name));
    }
    let text = String::from_utf8(bytes).map_err(|error| {
        let valid = &error.as_bytes()[..error.utf8_error().valid_up_to()];
        ConfigError::InvalidUtf8 {
            source_name: source_name.clone(),
            line: 1 + valid.iter().filter(|&&b| b == b'\n').count(),
        }
    })?;
    check_text(&text, &source_name)?;
    Ok(text)
}

fn too_large(source_name: &str) -> ConfigError {
    ConfigError::TooLarge {
        source_name: source_name.to_owned(),
        limit: MAX_FILE_BYTES,
    }
}

/// Refuses text over [`MAX_FILE_BYTES`] and any control character other than tab, newline and
/// carriage return (a NUL byte, even in a comment, would otherwise end the file for the parser).
pub fn check_text(text: &str, source_name: &str) -> Result<(), ConfigError> {
    if text.len() > MAX_FILE_BYTES {
        return Err(too_large(source_name));
    }
    for (index, line) in text.split('\n').enumerate() {
        let bad = line
            .chars()
            .enumerate()
            .find(|(_, c)| c.is_control() && !matches!(c, '\t' | '\r'));
        if let Some((column, character)) = bad {
            return Err(ConfigError::ControlCharacter {
                source_name: source_name.to_owned(),
                line: index + 1,
                column: column + 1,
                code: u32::from(character),
            });
        }
    }
    Ok(())
}

/// What a node expands to: nodes, and bytes of scalar text.
#[derive(Clone, Copy, Default)]
struct Size {
    nodes: usize,
    bytes: usize,
}

impl Size {
    fn add(&mut self, other: Size) {
        self.nodes = self.nodes.saturating_add(other.nodes);
        self.bytes = self.bytes.saturating_add(other.bytes);
    }
}

/// Walks the parser's events of `text` (which builds nothing) and refuses a document whose
/// expansion would exceed [`MAX_EXPANDED_NODES`] or [`MAX_EXPANDED_BYTES`], or nest deeper
/// than [`MAX_DEPTH`].
pub fn check_structure(text: &str, source_name: &str) -> Result<(), ConfigError> {
    let mut parser = Parser::new_from_str(text);
    // Expanded size of each anchored node, by anchor id.
    let mut sizes: HashMap<usize, Size> = HashMap::new();
    // The open lists and maps: (anchor id, expanded size so far).
    let mut open: Vec<(usize, Size)> = Vec::new();
    let mut total = Size::default();
    loop {
        let (event, mark) = parser
            .next_token()
            .map_err(|error| crate::syntax_error(&error, source_name))?;
        let added = match event {
            Event::StreamEnd => return Ok(()),
            Event::Scalar(value, _, anchor, _) => {
                let size = Size {
                    nodes: 1,
                    bytes: value.len(),
                };
                sizes.insert(anchor, size);
                size
            }
            Event::Alias(id) => sizes
                .get(&id)
                .copied()
                .unwrap_or(Size { nodes: 1, bytes: 0 }),
            Event::SequenceStart(anchor, _) | Event::MappingStart(anchor, _) => {
                // It counts itself now; its parent gets its whole size when it closes.
                let own = Size { nodes: 1, bytes: 0 };
                open.push((anchor, own));
                if open.len() > MAX_DEPTH {
                    return Err(ConfigError::TooDeep {
                        source_name: source_name.to_owned(),
                        line: mark.line(),
                        limit: MAX_DEPTH,
                    });
                }
                total.add(own);
                check_budget(total, source_name, mark.line())?;
                continue;
            }
            Event::SequenceEnd | Event::MappingEnd => {
                let Some((anchor, size)) = open.pop() else {
                    continue;
                };
                sizes.insert(anchor, size);
                if let Some(parent) = open.last_mut() {
                    parent.1.add(size);
                }
                continue;
            }
            _ => continue,
        };
        total.add(added);
        if let Some(parent) = open.last_mut() {
            parent.1.add(added);
        }
        check_budget(total, source_name, mark.line())?;
    }
}

/// Refuses a document whose expansion so far is over either budget.
fn check_budget(total: Size, source_name: &str, line: usize) -> Result<(), ConfigError> {
    let over = if total.nodes > MAX_EXPANDED_NODES {
        Some((MAX_EXPANDED_NODES, "nodes"))
    } else if total.bytes > MAX_EXPANDED_BYTES {
        Some((MAX_EXPANDED_BYTES, "bytes"))
    } else {
        None
    };
    match over {
        Some((limit, unit)) => Err(ConfigError::AliasExpansion {
            source_name: source_name.to_owned(),
            line,
            limit,
            unit,
        }),
        None => Ok(()),
    }
}
