//! The docs' parameter tables, generated from a parameter table: the README's tables are
//! compared with these by a test, so the docs cannot drift from the declaration.

use guppy_control::params::spec::Spec;

/// The header of every generated table.
const HEADER: &str = "| parameter | type | unit | default | rule | runtime | description |\n\
                      |---|---|---|---|---|---|---|\n";

/// `table` as a Markdown table: one row per parameter, in table order, each cell from the
/// declaration (`|` escaped).
pub fn markdown_table<S>(table: &[Spec<S>]) -> String {
    let mut out = String::from(HEADER);
    for spec in table {
        let unit = if spec.unit.is_empty() { "-" } else { spec.unit };
        let runtime = if spec.runtime { "yes" } else { "no" };
        let cells = [
            format!("`{}`", spec.name),
            spec.type_name(),
            unit.to_owned(),
            spec.default_text(),
            spec.rule_text(),
            runtime.to_owned(),
            spec.description.to_owned(),
        ];
        let escaped: Vec<String> = cells.iter().map(|cell| cell.replace('|', "\\|")).collect();
        out.push_str(&format!("| {} |\n", escaped.join(" | ")));
    }
    out
}
