//! docs/pwm.md's parameter table is the one generated from guppy-pwm's declaration
//! (`guppy_pwm::params::PWM`): it fails when they disagree.
//! `GUPPY_WRITE_DOCS=1 cargo test -p guppy-drive --test pwm_docs_table` rewrites it.
#![allow(clippy::unwrap_used, missing_docs)]

use guppy_config::param_map::{generated_table, markdown_table, with_generated_table};
use guppy_pwm::params::PWM;

const DOC: &str = "../../docs/pwm.md";
const MARKER: &str = "pwm";

#[test]
fn the_docs_table_is_the_declaration() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(DOC);
    let text = std::fs::read_to_string(&path).unwrap();
    let expected = markdown_table(PWM);
    if std::env::var_os("GUPPY_WRITE_DOCS").is_some() {
        let new = with_generated_table(&text, MARKER, &expected).unwrap();
        std::fs::write(&path, new).unwrap();
        return;
    }
    let found = generated_table(&text, MARKER).unwrap();
    assert!(
        found == expected,
        "docs/pwm.md's parameter table differs from the declaration; run \
         GUPPY_WRITE_DOCS=1 cargo test -p guppy-drive --test pwm_docs_table, or paste:\n{expected}"
    );
}
