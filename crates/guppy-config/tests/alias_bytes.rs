//! Issue 24 item 3: aliases of a long scalar. A params file of about 900 KB whose hundred
//! aliases repeat a 600 KB scalar holds few nodes and passed the node budget, then the loader
//! expanded it and `guppy check`, `node` and `tune` aborted; it is refused from the parser's
//! events, in bounded memory, by the budget of expanded bytes (60 MB of text here).

use guppy_config::{
    ConfigError, DEFAULT_NODE_NAME, MAX_EXPANDED_BYTES, MAX_FILE_BYTES, parse_params_str,
};

/// Counts the bytes this test binary holds, and their high-water mark.
#[global_allocator]
static ALLOCATOR: guppy_alloc_count::CountingAllocator = guppy_alloc_count::CountingAllocator;

const GUPPY: &str = include_str!("../../../config/guppy.yaml");

/// Guppy's file, a 600 KB scalar anchored, and `aliases` aliases of it in a list of
/// another node's parameters.
fn long_scalar_aliased(aliases: usize) -> String {
    let scalar = "a".repeat(600_000);
    let list = vec!["*big"; aliases].join(", ");
    format!(
        "{GUPPY}\nother_node:\n  ros__parameters:\n    big: &big {scalar}\n    copies: [{list}]\n"
    )
}

#[test]
fn aliases_of_a_long_scalar_are_refused_by_their_bytes() {
    let text = long_scalar_aliased(100);
    assert!(
        text.len() > 600_000 && text.len() < MAX_FILE_BYTES,
        "{}",
        text.len()
    );
    let before = guppy_alloc_count::counts().live_bytes;
    guppy_alloc_count::reset_peak();
    let error = parse_params_str(&text, DEFAULT_NODE_NAME, "long.yaml").expect_err("refused");
    let peak = guppy_alloc_count::counts()
        .peak_bytes
        .saturating_sub(before);
    match &error {
        ConfigError::AliasExpansion { unit, limit, .. } => {
            assert_eq!(*unit, "bytes");
            assert_eq!(*limit, MAX_EXPANDED_BYTES);
        }
        other => panic!("{other}"),
    }
    let message = error.to_string();
    assert!(message.starts_with("long.yaml:"), "{message}");
    assert!(message.contains("bytes"), "{message}");
    // The parser holds the scalar once or twice; expanding would take 60 MB.
    assert!(peak < 16 << 20, "peak {} bytes", peak);
}

#[test]
fn a_few_aliases_of_a_long_scalar_are_within_the_budget() {
    // 600 KB and 10 copies: 6.6 MB of text, under the 8 MiB budget; the parameters load
    // (the other node's are not the controller's).
    let text = long_scalar_aliased(10);
    parse_params_str(&text, DEFAULT_NODE_NAME, "few.yaml").expect("within the budget");
}
