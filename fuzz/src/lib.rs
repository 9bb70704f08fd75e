//! # guppy-fuzz
//!
//! A small byte-mutation fuzzer (no libFuzzer: `cargo fuzz` needs a nightly toolchain and
//! cargo-fuzz, which the project's CI does not have) and, in `tests/`, one target per parser
//! that reads outside input. Each target runs as an ordinary test for a time budget:
//!
//! - `GUPPY_FUZZ_SECONDS` (default [`DEFAULT_SECONDS`]): seconds per target. For a long run:
//!   `GUPPY_FUZZ_SECONDS=600 cargo test --profile ci -p guppy-fuzz -- --test-threads 1`.
//! - `GUPPY_FUZZ_SEED` (default fixed): the first random seed; a run is reproducible from its
//!   seed up to the number of cases the budget allowed.
//!
//! The fuzzer is not coverage-guided: it mutates the seed inputs (valid examples) with bit
//! flips, interesting bytes and tokens, insertions, deletions, duplications, splices, and
//! number literals replaced by extreme values (1e300, 1e-300, -0.0, 2^32, ...). The
//! target says whether an input got deep (past the first checks, e.g. parsed); deep mutants
//! are kept as further seeds far more often than shallow ones, and half of the bases are the
//! original seeds, so that the pool does not fill with inputs every parser refuses at once. A panic in the target is a
//! crash: the test fails and prints the input, escaped, to be turned into a regression test.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

/// Seconds per target when `GUPPY_FUZZ_SECONDS` is not set.
pub const DEFAULT_SECONDS: f64 = 10.0;
/// Largest input the mutator makes, bytes (parsers' own caps are tested separately).
pub const MAX_INPUT_BYTES: usize = 64 * 1024;
/// With at least this many mutants tried, some must have got deep: a mutation flips a few
/// bytes of an input that does, so none doing so means the target stopped looking deeper.
pub const MIN_MUTANTS_FOR_DEPTH: u64 = 100;

/// A small xorshift generator: reproducible from its seed, no dependency.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed` (0 is replaced, xorshift needs a non-zero state).
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    /// A number in `0..n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Bytes and tokens that parsers treat specially.
const TOKENS: &[&[u8]] = &[
    b"\0",
    b"\n",
    b"\r\n",
    b"\t",
    b"#",
    b",",
    b":",
    b"[",
    b"]",
    b"{",
    b"}",
    b"*a",
    b"&a ",
    b"- ",
    b"\"",
    b"'",
    b"1e308",
    b"-1e308",
    b"nan",
    b".nan",
    b".inf",
    b"-0",
    b"1e-300",
    b"4294967295",
    b"18446744073709551616",
    b"\xff\xfe",
    b"\xc3",
    b"!!binary ",
    b"~",
    b"null",
    b"\x7f",
    b"\x1b",
    b"\xef\xbb\xbf",
];

/// `input` changed by one to eight random mutations; `other` is spliced from.
pub fn mutate(rng: &mut Rng, input: &[u8], other: &[u8]) -> Vec<u8> {
    let mut data = input.to_vec();
    for _ in 0..1 + rng.below(8) {
        let at = rng.below(data.len() + 1);
        match rng.below(8) {
            7 => replace_number(rng, &mut data, at),
            0 if !data.is_empty() => {
                let i = at.min(data.len() - 1);
                data[i] ^= 1 << rng.below(8);
            }
            1 if !data.is_empty() => {
                let i = at.min(data.len() - 1);
                data[i] = [0, 0xff, 0x7f, 0x80, 0x01, b'9'][rng.below(6)];
            }
            2 => {
                let token = TOKENS[rng.below(TOKENS.len())];
                data.splice(at..at, token.iter().copied());
            }
            3 => {
                let end = (at + 1 + rng.below(16)).min(data.len());
                data.drain(at..end);
            }
            4 => {
                let end = (at + 1 + rng.below(64)).min(data.len());
                let copy = data[at..end].to_vec();
                data.splice(at..at, copy);
            }
            5 if !other.is_empty() => {
                let from = rng.below(other.len());
                let end = (from + 1 + rng.below(64)).min(other.len());
                data.splice(at..at, other[from..end].iter().copied());
            }
            _ => {
                let byte = (rng.next_u64() & 0xff) as u8;
                data.insert(at, byte);
            }
        }
    }
    data.truncate(MAX_INPUT_BYTES);
    data
}

/// Extreme numbers for [`replace_number`].
const EXTREMES: &[&[u8]] = &[
    b"1e300",
    b"-1e300",
    b"1e-300",
    b"0",
    b"-0.0",
    b"1e20",
    b"-1",
    b"4294967296",
    b"nan",
    b".inf",
    b"9223372036854775807",
    b"1e9",
    b"0.0000001",
];

/// Replaces the number literal at or after `at` in text-like `data` by an extreme value: the
/// mutation that finds ranges nobody checked (a latency of 1e300 s, a rate of 1e-300 Hz).
fn replace_number(rng: &mut Rng, data: &mut Vec<u8>, at: usize) {
    let is_number = |b: u8| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-');
    let Some(start) = data
        .iter()
        .skip(at)
        .position(u8::is_ascii_digit)
        .map(|p| p + at)
    else {
        return;
    };
    let start = (0..start)
        .rev()
        .take_while(|&i| is_number(data[i]))
        .last()
        .unwrap_or(start);
    let end = (start..data.len())
        .find(|&i| !is_number(data[i]))
        .unwrap_or(data.len());
    let value = EXTREMES[rng.below(EXTREMES.len())];
    data.splice(start..end, value.iter().copied());
}

/// What a run did, for the test's output.
#[derive(Clone, Copy, Debug)]
pub struct Summary {
    /// Inputs tried.
    pub cases: u64,
    /// Inputs the target reported as deep (past its first checks).
    pub deep: u64,
    /// Wall-clock time spent.
    pub elapsed: Duration,
    /// The seed the run started from.
    pub seed: u64,
}

fn budget() -> Duration {
    let seconds = std::env::var("GUPPY_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0 && *s <= 1e6)
        .unwrap_or(DEFAULT_SECONDS);
    Duration::from_secs_f64(seconds)
}

fn first_seed(name: &str) -> u64 {
    let fixed = name.bytes().fold(0x9e37_79b9_7f4a_7c15_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    std::env::var("GUPPY_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(fixed)
}

/// Panics when `mutants` (at least [`MIN_MUTANTS_FOR_DEPTH`]) were tried and none got deep.
fn check_depth(name: &str, mutants: u64, deep: u64) {
    assert!(
        mutants < MIN_MUTANTS_FOR_DEPTH || deep > 0,
        "{name}: none of {mutants} mutants got past the first checks"
    );
}

/// Runs `target` on the seeds, then on mutants of them until the time budget is spent (at
/// least once on every seed). Panics, with the input escaped, if `target` panics; panics too if
/// no seed gets deep, or if none of at least [`MIN_MUTANTS_FOR_DEPTH`] mutants does.
pub fn fuzz(name: &str, seeds: &[Vec<u8>], mut target: impl FnMut(&[u8]) -> bool) -> Summary {
    assert!(!seeds.is_empty(), "{name}: no seed inputs");
    let seed = first_seed(name);
    let mut rng = Rng::new(seed);
    let mut pool: Vec<Vec<u8>> = seeds.to_vec();
    let started = Instant::now();
    let budget = budget();
    let mut cases = 0u64;
    let mut deep = 0u64;
    let mut run = |input: &[u8], cases: &mut u64| -> bool {
        *cases += 1;
        match catch_unwind(AssertUnwindSafe(|| target(input))) {
            Ok(went_deep) => went_deep,
            Err(_) => panic!(
                "{name}: crash on input {:?} (seed {seed}, case {cases})",
                input.escape_ascii().to_string()
            ),
        }
    };
    // Some seeds are shallow on purpose (a frame too long, a bad line); none getting deep
    // means the target (or the parser) changed under them, and the mutants would only test
    // the first checks.
    let mut seeds_deep = 0u64;
    for input in seeds {
        seeds_deep += u64::from(run(input, &mut cases));
    }
    assert!(
        seeds_deep > 0,
        "{name}: none of the {} seeds gets past the first checks any more: update the seeds",
        seeds.len()
    );
    while started.elapsed() < budget {
        let from = if rng.below(2) == 0 {
            seeds.len()
        } else {
            pool.len()
        };
        let base = &pool[rng.below(from)];
        let other = &pool[rng.below(pool.len())];
        let input = mutate(&mut rng, base, other);
        let went_deep = run(&input, &mut cases);
        deep += u64::from(went_deep);
        // Keep some mutants so that mutations compound; bounded so memory stays small.
        let keep = if went_deep { 8 } else { 512 };
        if rng.below(keep) == 0 && pool.len() < 4096 {
            pool.push(input);
        }
    }
    check_depth(name, cases - seeds.len() as u64, deep);
    let summary = Summary {
        cases,
        deep,
        elapsed: started.elapsed(),
        seed,
    };
    eprintln!(
        "fuzz {name}: {} cases ({} deep) in {:.1} s, seed {seed}, no crash",
        summary.cases,
        summary.deep,
        summary.elapsed.as_secs_f64()
    );
    summary
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutants_differ_and_stay_bounded() {
        let mut rng = Rng::new(7);
        let seed = b"motor_positions: [0.1, 0.2]\n".to_vec();
        let mut changed = 0;
        for _ in 0..1000 {
            let m = mutate(&mut rng, &seed, &seed);
            assert!(m.len() <= MAX_INPUT_BYTES);
            changed += usize::from(m != seed);
        }
        assert!(changed > 900, "only {changed} of 1000 mutants differ");
    }

    #[test]
    fn seeds_that_all_stay_shallow_fail_the_run() {
        let result = catch_unwind(|| fuzz("shallow", &[b"abc".to_vec(), b"x".to_vec()], |_| false));
        let message = *result
            .expect_err("no seed gets deep")
            .downcast::<String>()
            .expect("message");
        assert!(
            message.contains("none of the 2 seeds gets past"),
            "{message}"
        );
    }

    #[test]
    fn mutants_that_never_get_deep_fail_the_run() {
        check_depth("some", MIN_MUTANTS_FOR_DEPTH, 1);
        check_depth("few", MIN_MUTANTS_FOR_DEPTH - 1, 0);
        let result = catch_unwind(|| check_depth("none", MIN_MUTANTS_FOR_DEPTH, 0));
        let message = *result
            .expect_err("no mutant got deep")
            .downcast::<String>()
            .expect("message");
        assert!(
            message.contains("none of 100 mutants got past"),
            "{message}"
        );
    }

    #[test]
    fn a_crash_is_reported_with_its_input() {
        let result = catch_unwind(|| {
            fuzz("crash", &[b"abc".to_vec()], |input| {
                assert!(!input.starts_with(b"abc"), "boom");
                true
            })
        });
        let message = *result
            .expect_err("the target panics")
            .downcast::<String>()
            .expect("message");
        assert!(message.contains("crash on input \"abc\""), "{message}");
    }
}
