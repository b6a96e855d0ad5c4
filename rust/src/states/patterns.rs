//! Pattern sets: every combination with given numbers of contacts per state.
//!
//! A [`Pattern`] is (n1, n2, n3), n1 contacts in state 1, n2 in state 2 and n3 in state 3, with
//! n1 + n2 + n3 = nc; or one of the three counts is the rest, which fits any nc at least the
//! other two: (n1, n2, rest) puts the rest detached, (n1, rest, n3) sliding and (rest, n2, n3)
//! sticking. A pattern set enumerates its patterns in the given order; inside one, the state-1
//! subset (lexicographic over all contacts) runs slowest, then the state-2 subset of the
//! remaining contacts (lexicographic over them). Patterns that do not fit nc, or that repeat one
//! before them once fitted (say (2, 2, rest) and (2, 2, 1) at nc = 5), are skipped, so the set
//! has no duplicates: distinct (n1, n2) have disjoint sets.

use super::{binomial, next_subset, unrank_subset, CombinationSet, Cursor, Kind, COUNT_OVERFLOW};

/// Numbers of contacts per state; a `None` count is the rest (nc minus the other two). At most
/// one count is `None` ([`Pattern::new`]); a pattern with more fits no nc.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Pattern {
    pub n1: Option<usize>,
    pub n2: Option<usize>,
    pub n3: Option<usize>,
}

impl Pattern {
    /// The pattern of the three counts, `None` when more than one of them is the rest.
    pub fn new(n1: Option<usize>, n2: Option<usize>, n3: Option<usize>) -> Option<Self> {
        let rests = [n1, n2, n3].iter().filter(|n| n.is_none()).count();
        (rests <= 1).then_some(Pattern { n1, n2, n3 })
    }

    /// n1 in state 1, n2 in state 2, the rest detached.
    pub fn rest(n1: usize, n2: usize) -> Self {
        Pattern { n1: Some(n1), n2: Some(n2), n3: None }
    }

    /// Exactly n1, n2 and n3 contacts in states 1, 2 and 3 (fits nc = n1 + n2 + n3 only).
    pub fn exact(n1: usize, n2: usize, n3: usize) -> Self {
        Pattern { n1: Some(n1), n2: Some(n2), n3: Some(n3) }
    }

    /// (n1, n2) for `nc` contacts, `None` when the pattern does not fit.
    pub fn fit(&self, nc: usize) -> Option<(usize, usize)> {
        let rest = |a: usize, b: usize| nc.checked_sub(a.checked_add(b)?);
        match (self.n1, self.n2, self.n3) {
            (Some(n1), Some(n2), Some(n3)) => (n1.checked_add(n2)?.checked_add(n3)? == nc).then_some((n1, n2)),
            (Some(n1), Some(n2), None) => rest(n1, n2).map(|_| (n1, n2)),
            (Some(n1), None, Some(n3)) => rest(n1, n3).map(|n2| (n1, n2)),
            (None, Some(n2), Some(n3)) => rest(n2, n3).map(|n1| (n1, n2)),
            _ => None,
        }
    }

    /// C(nc, n1) · C(nc − n1, n2) combinations for `nc` contacts (0 when it does not fit).
    pub fn count(&self, nc: usize) -> u64 {
        self.fit(nc).map_or(0, |(n1, n2)| fitted_count(nc, n1, n2))
    }
}

/// Every pattern of `nc` contacts, (n1, n2, nc − n1 − n2) for n1 = 0..=nc and n2 = 0..=nc − n1
/// (n1 slowest): the order of a pattern profile ([`crate::score::Scorer::profile`], the
/// results' `pattern_pgr`), (nc + 1)(nc + 2)/2 patterns.
pub fn profile_patterns(nc: usize) -> impl Iterator<Item = Pattern> {
    (0..=nc).flat_map(move |n1| (0..=nc - n1).map(move |n2| Pattern::exact(n1, n2, nc - n1 - n2)))
}

fn fitted_count(nc: usize, n1: usize, n2: usize) -> u64 {
    binomial(nc, n1).and_then(|a| a.checked_mul(binomial(nc - n1, n2)?)).unwrap_or(COUNT_OVERFLOW)
}

/// The fitted, distinct patterns of a set and the index of each one's first combination.
#[derive(Clone, Debug)]
pub(super) struct Fitted {
    counts: Vec<(usize, usize)>,
    starts: Vec<u64>,
}

impl Fitted {
    /// The position of the fitted pattern (n1, n2), if the set has it.
    pub(super) fn position(&self, c: (usize, usize)) -> Option<usize> {
        self.counts.iter().position(|&x| x == c)
    }

    /// The index of pattern `p`'s first combination.
    pub(super) fn start(&self, p: usize) -> u64 {
        self.starts[p]
    }
}

impl CombinationSet {
    /// Every combination of the patterns that fit `nc` contacts, in the patterns' order,
    /// without duplicates: Σ C(nc, n1) · C(nc − n1, n2) over the distinct fitted patterns.
    pub fn patterns(nc: usize, patterns: &[Pattern]) -> Self {
        let (mut counts, mut starts) = (Vec::new(), Vec::new());
        let mut total: u64 = 0;
        for p in patterns {
            let Some(c) = p.fit(nc) else { continue };
            if counts.contains(&c) {
                continue;
            }
            starts.push(total);
            counts.push(c);
            total = total.saturating_add(fitted_count(nc, c.0, c.1));
        }
        CombinationSet { nc, kind: Kind::Patterns(Fitted { counts, starts }), count: total }
    }
}

impl Cursor<'_> {
    fn start_pattern(&mut self, (n1, n2): (usize, usize), outer: u64, inner: u64) {
        let nc = self.set.nc;
        unrank_subset(nc, n1, outer, &mut self.a);
        self.rebuild_rest();
        unrank_subset(nc - n1, n2, inner, &mut self.b);
    }

    /// Seek in a pattern set: the pattern, then the state-1 subset, then the state-2 subset.
    pub(super) fn seek_pattern(&mut self, f: &Fitted, idx: u64) {
        let p = f.starts.partition_point(|&s| s <= idx).saturating_sub(1);
        let (n1, n2) = f.counts[p];
        let inner = binomial(self.set.nc - n1, n2).unwrap_or(u64::MAX);
        let r = idx - f.starts[p];
        self.phase = p;
        self.start_pattern((n1, n2), r / inner, r % inner);
    }

    /// Step in a pattern set; false after the last combination of the last pattern.
    pub(super) fn advance_pattern(&mut self, f: &Fitted) -> bool {
        let m = self.rest.len();
        if next_subset(m, &mut self.b) {
            return true;
        }
        let nc = self.set.nc;
        if next_subset(nc, &mut self.a) {
            self.rebuild_rest();
            let n2 = self.b.len();
            self.b.clear();
            self.b.extend(0..n2);
            return true;
        }
        if self.phase + 1 < f.counts.len() {
            self.phase += 1;
            self.start_pattern(f.counts[self.phase], 0, 0);
            return true;
        }
        false
    }
}
