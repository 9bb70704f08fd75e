//! [`MotorSet`]: a fixed-size set of motor indices (positions in [`crate::T200Config::ids`]),
//! `Copy` and heap-free, so the control loop can keep one per round.

use guppy_control::MAX_MOTORS;
use std::fmt;

const _: () = assert!(MAX_MOTORS <= 16, "MotorSet holds its motors in a u16");

/// A set of motors by index (`m0` = bit 0), at most [`MAX_MOTORS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct MotorSet(u16);

impl MotorSet {
    /// No motor.
    pub const EMPTY: MotorSet = MotorSet(0);

    /// Motors `0..count` (`count` is capped at [`MAX_MOTORS`]).
    #[must_use]
    pub const fn first(count: usize) -> MotorSet {
        if count >= MAX_MOTORS {
            MotorSet(u16::MAX >> (16 - MAX_MOTORS))
        } else {
            MotorSet((1u16 << count) - 1)
        }
    }

    /// Whether motor `i` is in the set.
    #[must_use]
    pub const fn contains(self, i: usize) -> bool {
        i < MAX_MOTORS && self.0 & (1 << i) != 0
    }

    /// Adds motor `i` (an index of [`MAX_MOTORS`] or more is ignored).
    pub fn insert(&mut self, i: usize) {
        if i < MAX_MOTORS {
            self.0 |= 1 << i;
        }
    }

    /// Removes motor `i`.
    pub fn remove(&mut self, i: usize) {
        if i < MAX_MOTORS {
            self.0 &= !(1 << i);
        }
    }

    /// Number of motors in the set.
    #[must_use]
    pub const fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// Whether the set is empty.
    #[must_use]
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The motors in `self` or in `other`.
    #[must_use]
    pub const fn union(self, other: MotorSet) -> MotorSet {
        MotorSet(self.0 | other.0)
    }

    /// The motors of `self` that are not in `other`.
    #[must_use]
    pub const fn without(self, other: MotorSet) -> MotorSet {
        MotorSet(self.0 & !other.0)
    }

    /// The motors in the set, in index order.
    pub fn iter(self) -> impl Iterator<Item = usize> {
        (0..MAX_MOTORS).filter(move |&i| self.contains(i))
    }
}

/// `m2, m5`, or `none`.
impl fmt::Display for MotorSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_empty() {
            return f.write_str("none");
        }
        for (k, i) in self.iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            write!(f, "m{i}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_operations() {
        let mut set = MotorSet::EMPTY;
        assert!(set.is_empty());
        assert_eq!(set.to_string(), "none");
        set.insert(2);
        set.insert(5);
        set.insert(MAX_MOTORS);
        assert_eq!(
            (set.len(), set.contains(2), set.contains(3)),
            (2, true, false)
        );
        assert_eq!(set.iter().collect::<Vec<_>>(), vec![2, 5]);
        assert_eq!(set.to_string(), "m2, m5");
        set.remove(2);
        assert_eq!(set.to_string(), "m5");
        assert_eq!(MotorSet::first(8).without(set).len(), 7);
        assert_eq!(set.union(MotorSet::first(2)).to_string(), "m0, m1, m5");
        assert_eq!(MotorSet::first(MAX_MOTORS).len(), MAX_MOTORS);
        assert_eq!(MotorSet::first(0), MotorSet::EMPTY);
    }
}
