//! The README's controller parameter table is the one generated from the declaration
//! (`guppy_control::params::table::CONTROLLER`): it fails when they disagree.
//! `GUPPY_WRITE_DOCS=1 cargo test -p guppy-config --test docs_tables` rewrites it.

use guppy_config::param_map::{generated_table, markdown_table, with_generated_table};
use guppy_control::params::table::CONTROLLER;

const README: &str = "../../README.md";
const MARKER: &str = "controller";

#[test]
fn the_readme_table_is_the_declaration() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(README);
    let text = std::fs::read_to_string(&path).expect("README.md");
    let expected = markdown_table(CONTROLLER);
    if std::env::var_os("GUPPY_WRITE_DOCS").is_some() {
        let new = with_generated_table(&text, MARKER, &expected).expect("markers in README.md");
        std::fs::write(&path, new).expect("README.md written");
        return;
    }
    let found = generated_table(&text, MARKER).expect("the controller table's markers");
    assert!(
        found == expected,
        "README.md's controller parameter table differs from the declaration; run \
         GUPPY_WRITE_DOCS=1 cargo test -p guppy-config --test docs_tables, or paste:\n{expected}"
    );
}

#[test]
fn every_parameter_has_a_row_and_a_description() {
    let table = markdown_table(CONTROLLER);
    for spec in CONTROLLER {
        assert!(
            table.contains(&format!("| `{}` |", spec.name)),
            "{}",
            spec.name
        );
        assert!(!spec.description.is_empty(), "{}", spec.name);
    }
    assert_eq!(table.lines().count(), CONTROLLER.len() + 2);
}
