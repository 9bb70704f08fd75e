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

/// The line that opens generated table `marker` in a Markdown file.
pub fn table_begin(marker: &str) -> String {
    format!(
        "<!-- parameter table {marker}: generated from its declaration; \
         GUPPY_WRITE_DOCS=1 and the docs test rewrite it -->\n"
    )
}

/// The line that closes generated table `marker`.
pub fn table_end(marker: &str) -> String {
    format!("<!-- end of parameter table {marker} -->")
}

/// The text of generated table `marker` in `document`, between its two marker lines; `None`
/// when the markers are missing.
pub fn generated_table<'a>(document: &'a str, marker: &str) -> Option<&'a str> {
    let begin = table_begin(marker);
    let start = document.find(&begin)? + begin.len();
    let length = document[start..].find(&table_end(marker))?;
    Some(&document[start..start + length])
}

/// `document` with generated table `marker` replaced by `table`; `None` when the markers are
/// missing.
pub fn with_generated_table(document: &str, marker: &str, table: &str) -> Option<String> {
    let old = generated_table(document, marker)?;
    let start = old.as_ptr() as usize - document.as_ptr() as usize;
    Some(format!(
        "{}{table}{}",
        &document[..start],
        &document[start + old.len()..]
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_generated_table_is_found_and_replaced() {
        let document = format!(
            "intro\n{}| old |\n{}\nafter\n",
            table_begin("x"),
            table_end("x")
        );
        assert_eq!(generated_table(&document, "x"), Some("| old |\n"));
        assert_eq!(generated_table(&document, "y"), None);
        let new = with_generated_table(&document, "x", "| new |\n").expect("markers");
        assert_eq!(generated_table(&new, "x"), Some("| new |\n"));
        assert!(new.starts_with("intro\n") && new.ends_with("\nafter\n"));
    }
}
