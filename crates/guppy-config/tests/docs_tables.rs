//! The README's parameter tables are the ones generated from the declarations (the controller's
//! `guppy_control::params::table::CONTROLLER`, the node's `guppy_config::node_params::NODE`):
//! each test fails when its table and its declaration disagree.
//! `GUPPY_WRITE_DOCS=1 cargo test -p guppy-config --test docs_tables` rewrites them.

use guppy_config::node_params::NODE;
use guppy_config::param_map::{generated_table, markdown_table, with_generated_table};
use guppy_control::params::spec::Spec;
use guppy_control::params::table::CONTROLLER;

const README: &str = "../../README.md";

/// The tests run in parallel; with GUPPY_WRITE_DOCS each rewrites README.md, one at a time.
static README_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Checks (or, with GUPPY_WRITE_DOCS, rewrites) the README table between `marker`'s markers.
fn check_readme_table<S>(marker: &str, table: &[Spec<S>]) {
    let _only_writer = README_LOCK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(README);
    let text = std::fs::read_to_string(&path).expect("README.md");
    let expected = markdown_table(table);
    if std::env::var_os("GUPPY_WRITE_DOCS").is_some() {
        let new = with_generated_table(&text, marker, &expected).expect("markers in README.md");
        std::fs::write(&path, new).expect("README.md written");
        return;
    }
    let found = generated_table(&text, marker).expect("the table's markers");
    assert!(
        found == expected,
        "README.md's {marker} parameter table differs from the declaration; run \
         GUPPY_WRITE_DOCS=1 cargo test -p guppy-config --test docs_tables, or paste:\n{expected}"
    );
}

/// Every entry has a row and a description, and the table has nothing else.
fn check_rows<S>(table: &[Spec<S>]) {
    let markdown = markdown_table(table);
    for spec in table {
        let row = format!("| `{}` |", spec.name);
        assert!(markdown.contains(&row), "{}", spec.name);
        assert!(!spec.description.is_empty(), "{}", spec.name);
    }
    assert_eq!(markdown.lines().count(), table.len() + 2);
}

#[test]
fn the_readme_controller_table_is_the_declaration() {
    check_readme_table("controller", CONTROLLER);
}

#[test]
fn the_readme_node_table_is_the_declaration() {
    check_readme_table("node", NODE);
}

#[test]
fn every_parameter_has_a_row_and_a_description() {
    check_rows(CONTROLLER);
    check_rows(NODE);
}
