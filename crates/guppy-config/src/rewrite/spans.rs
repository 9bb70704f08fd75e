//! Where each parameter of the node's sections is written in a params file: the bytes of its
//! value's scalars, found on the YAML parser's event stream, so that a block list (`name:`
//! then `- 1.0` lines), a flow list over several lines and a file with CRLF line ends are
//! located exactly as the reader reads them, and everything between the scalars (indentation,
//! `-`, commas, comments, line ends) can be kept byte for byte.

use std::collections::HashMap;
use std::str::Chars;

use yaml_rust2::ScanError;
use yaml_rust2::parser::{Event, Parser};
use yaml_rust2::scanner::{Marker, TScalarStyle};

use crate::ROS_PARAMETERS_KEY;

/// A plain scalar's text in the file: bytes `start..end`, on `line` (1-based).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Span {
    pub start: usize,
    pub end: usize,
    pub line: usize,
}

/// How a parameter's value is written.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Written {
    /// One plain scalar.
    Scalar(Span),
    /// A list of plain scalars; `one_line` is the byte range of `[...]` when it is a flow
    /// list on one line (which can take a list of another length).
    List {
        items: Vec<Span>,
        one_line: Option<(usize, usize)>,
    },
}

/// One parameter's entry in one of the node's sections.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Entry {
    /// The section's index in the node's keys (least specific first).
    pub rank: usize,
    /// The line of the parameter's key (1-based).
    pub line: usize,
    /// Where its value is, or why it cannot be replaced in place (the line it is on, and the
    /// cause).
    pub value: Result<Written, (usize, String)>,
}

/// Every parameter set in the `ros__parameters` of the top-level sections `node_keys` (least
/// specific first; nested maps give dotted names, as the reader flattens them), with the
/// entry of the most specific section that sets it.
pub(super) fn locate(
    text: &str,
    node_keys: &[String],
) -> Result<HashMap<String, Entry>, ScanError> {
    let mut events = Events::new(text);
    let mut found = HashMap::new();
    loop {
        let (event, _) = events.next()?;
        match event {
            Event::StreamEnd => return Ok(found),
            Event::MappingStart(..) => sections(&mut events, node_keys, &mut found)?,
            Event::SequenceStart(..) => events.skip_rest()?,
            _ => {}
        }
    }
}

/// The parser's events with byte offsets (the parser's marks count characters).
struct Events<'a> {
    parser: Parser<Chars<'a>>,
    text: &'a str,
    /// The byte offset of each character, only for text that is not ASCII.
    offsets: Option<Vec<usize>>,
}

impl<'a> Events<'a> {
    fn new(text: &'a str) -> Self {
        let offsets = (!text.is_ascii()).then(|| text.char_indices().map(|(b, _)| b).collect());
        Self {
            parser: Parser::new_from_str(text),
            text,
            offsets,
        }
    }

    fn next(&mut self) -> Result<(Event, Marker), ScanError> {
        self.parser.next_token()
    }

    fn byte(&self, mark: &Marker) -> usize {
        match &self.offsets {
            None => mark.index(),
            Some(offsets) => offsets
                .get(mark.index())
                .copied()
                .unwrap_or(self.text.len()),
        }
    }

    /// Skips what is left of a list or map whose start was just read.
    fn skip_rest(&mut self) -> Result<(), ScanError> {
        let mut depth = 1usize;
        while depth > 0 {
            match self.next()?.0 {
                Event::SequenceStart(..) | Event::MappingStart(..) => depth += 1,
                Event::SequenceEnd | Event::MappingEnd => depth -= 1,
                Event::StreamEnd => return Ok(()),
                _ => {}
            }
        }
        Ok(())
    }

    /// Skips the node `event` starts.
    fn skip_node(&mut self, event: &Event) -> Result<(), ScanError> {
        match event {
            Event::SequenceStart(..) | Event::MappingStart(..) => self.skip_rest(),
            _ => Ok(()),
        }
    }

    /// The key of a map entry: its text if a scalar, `None` at the map's end; a list or map
    /// used as a key is skipped (`Some(None)`: its value must be skipped too).
    fn key(&mut self) -> Result<Option<Option<(String, Marker)>>, ScanError> {
        let (event, mark) = self.next()?;
        match event {
            Event::MappingEnd | Event::StreamEnd => Ok(None),
            Event::Scalar(key, ..) => Ok(Some(Some((key, mark)))),
            other => {
                self.skip_node(&other)?;
                Ok(Some(None))
            }
        }
    }
}

/// The top-level map: the entries of the node's sections.
fn sections(
    events: &mut Events,
    node_keys: &[String],
    found: &mut HashMap<String, Entry>,
) -> Result<(), ScanError> {
    while let Some(key) = events.key()? {
        let (event, _) = events.next()?;
        let rank = key.and_then(|(key, _)| node_keys.iter().position(|k| *k == key));
        match (rank, &event) {
            (Some(rank), Event::MappingStart(..)) => section(events, rank, found)?,
            _ => events.skip_node(&event)?,
        }
    }
    Ok(())
}

/// A node's section: the entries of its `ros__parameters`.
fn section(
    events: &mut Events,
    rank: usize,
    found: &mut HashMap<String, Entry>,
) -> Result<(), ScanError> {
    while let Some(key) = events.key()? {
        let (event, _) = events.next()?;
        let is_parameters = key.is_some_and(|(key, _)| key == ROS_PARAMETERS_KEY);
        match (is_parameters, &event) {
            (true, Event::MappingStart(..)) => parameters(events, rank, "", found)?,
            _ => events.skip_node(&event)?,
        }
    }
    Ok(())
}

/// The entries of a `ros__parameters` map, or of a map nested in it under `prefix`.
fn parameters(
    events: &mut Events,
    rank: usize,
    prefix: &str,
    found: &mut HashMap<String, Entry>,
) -> Result<(), ScanError> {
    while let Some(key) = events.key()? {
        let (event, mark) = events.next()?;
        let Some((key, key_mark)) = key else {
            events.skip_node(&event)?;
            continue;
        };
        let name = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        if let Event::MappingStart(..) = event {
            parameters(events, rank, &name, found)?;
            continue;
        }
        let value = written(events, event, mark)?;
        let entry = Entry {
            rank,
            line: key_mark.line(),
            value,
        };
        // The most specific section's entry is the one in force (a later one at the same
        // rank is a duplicate, which the reader refuses).
        if found.get(&name).is_none_or(|old| rank >= old.rank) {
            found.insert(name, entry);
        }
    }
    Ok(())
}

/// How the value that `event` (at `mark`) starts is written.
fn written(
    events: &mut Events,
    event: Event,
    mark: Marker,
) -> Result<Result<Written, (usize, String)>, ScanError> {
    match event {
        Event::Scalar(value, style, anchor, tag) => {
            Ok(plain(events, &value, style, anchor, tag.is_some(), mark).map(Written::Scalar))
        }
        Event::SequenceStart(anchor, tag) => list(events, anchor, tag.is_some(), mark),
        Event::Alias(_) => Ok(Err((
            mark.line(),
            "it is an alias (`*name`): the value it names is shared".to_owned(),
        ))),
        other => {
            events.skip_node(&other)?;
            Ok(Err((
                mark.line(),
                "it is not a scalar or a list".to_owned(),
            )))
        }
    }
}

/// The span of a plain scalar, or why it is not one that can be replaced.
fn plain(
    events: &Events,
    value: &str,
    style: TScalarStyle,
    anchor: usize,
    tagged: bool,
    mark: Marker,
) -> Result<Span, (usize, String)> {
    let line = mark.line();
    let refuse = |why: &str| Err((line, why.to_owned()));
    if anchor != 0 {
        return refuse("it has an anchor (`&name`): aliases elsewhere share it");
    }
    if tagged {
        return refuse("it has a tag (`!name`)");
    }
    match style {
        TScalarStyle::Plain => {}
        TScalarStyle::SingleQuoted | TScalarStyle::DoubleQuoted => {
            return refuse("it is quoted");
        }
        TScalarStyle::Literal | TScalarStyle::Folded => {
            return refuse("it is a block scalar (`|` or `>`)");
        }
    }
    if value.is_empty() {
        return refuse("it has no value");
    }
    let start = events.byte(&mark);
    let end = start + value.len();
    // A plain scalar has no escapes: its text is its value unless it is folded over lines.
    if events.text.get(start..end) != Some(value) {
        return refuse("it is a plain scalar written over several lines");
    }
    Ok(Span { start, end, line })
}

/// A list's scalars, or why it cannot be replaced item by item.
fn list(
    events: &mut Events,
    anchor: usize,
    tagged: bool,
    start: Marker,
) -> Result<Result<Written, (usize, String)>, ScanError> {
    let mut items = Vec::new();
    let mut refused = None;
    if anchor != 0 {
        refused = Some((
            start.line(),
            "it has an anchor (`&name`): aliases elsewhere share it".to_owned(),
        ));
    } else if tagged {
        refused = Some((start.line(), "it has a tag (`!name`)".to_owned()));
    }
    loop {
        let (event, mark) = events.next()?;
        match event {
            Event::SequenceEnd | Event::StreamEnd => {
                if let Some(why) = refused {
                    return Ok(Err(why));
                }
                let (open, close) = (events.byte(&start), events.byte(&mark));
                let bytes = events.text.as_bytes();
                let flow = bytes.get(open) == Some(&b'[') && bytes.get(close) == Some(&b']');
                let one_line = (flow && mark.line() == start.line()).then_some((open, close + 1));
                return Ok(Ok(Written::List { items, one_line }));
            }
            Event::Scalar(value, style, anchor, tag) => {
                match plain(events, &value, style, anchor, tag.is_some(), mark) {
                    Ok(span) => items.push(span),
                    Err(why) => {
                        refused.get_or_insert(why);
                    }
                }
            }
            Event::Alias(_) => {
                refused.get_or_insert((mark.line(), "an item is an alias (`*name`)".to_owned()));
            }
            other => {
                events.skip_node(&other)?;
                refused
                    .get_or_insert((mark.line(), "an item is itself a list or a map".to_owned()));
            }
        }
    }
}
