//! The position of a combination in a set's enumeration order: the inverse of
//! [`CombinationSet::cursor`] (`rank(cursor(i).states()) == Some(i)`), `None` for a combination
//! the set does not hold. The learner uses it for what a budget (`evaluate --budget`) reaches:
//! the first N combinations of a set hold the combination at rank r exactly when r < N.

use super::{binomial, pow, CombinationSet, Kind};

/// Lexicographic rank of the sorted k-subset `s` of 0..n (the inverse of `unrank_subset`);
/// None when it does not fit in 64 bits.
fn rank_subset(n: usize, s: &[usize]) -> Option<u64> {
    let k = s.len();
    let mut r: u64 = 0;
    let mut x = 0;
    for (i, &v) in s.iter().enumerate() {
        while x < v {
            r = r.checked_add(binomial(n - x - 1, k - i - 1)?)?;
            x += 1;
        }
        x = v + 1;
    }
    Some(r)
}

/// `a · b + c` in 64 bits (None when it does not fit); `b` is needed only when a ≠ 0, so a
/// first block whose size overflows still ranks its own combinations.
fn mul_add(a: u64, b: Option<u64>, c: u64) -> Option<u64> {
    if a == 0 {
        Some(c)
    } else {
        a.checked_mul(b?)?.checked_add(c)
    }
}

/// The contacts in state `state`, in order.
fn positions(states: &[u8], state: u8) -> Vec<usize> {
    states.iter().enumerate().filter(|(_, &s)| s == state).map(|(i, _)| i).collect()
}

/// The state-2 contacts of `states` as positions among its contacts not in state 1.
fn twos_among_rest(states: &[u8]) -> Vec<usize> {
    states.iter().filter(|&&s| s != 1).enumerate().filter(|&(_, &s)| s == 2).map(|(j, _)| j).collect()
}

impl CombinationSet {
    /// The index of `states` in this set's order, `None` when the set does not hold it (or
    /// `states` has another length or a digit outside 1..=3, or the index does not fit in 64
    /// bits: every step is checked arithmetic).
    pub fn rank(&self, states: &[u8]) -> Option<u64> {
        let nc = self.nc;
        if states.len() != nc || states.iter().any(|&s| !(1..=3).contains(&s)) {
            return None;
        }
        let ones = positions(states, 1);
        let n1 = ones.len();
        let twos = twos_among_rest(states);
        let n2 = twos.len();
        let r = match &self.kind {
            Kind::Odometer { free, base } => {
                let mut is_free = vec![false; nc];
                free.iter().for_each(|&p| is_free[p] = true);
                if (0..nc).any(|i| !is_free[i] && states[i] != base[i]) {
                    return None;
                }
                free.iter().try_fold(0u64, |r, &p| r.checked_mul(3)?.checked_add(u64::from(states[p] - 1)))?
            }
            Kind::Subsets { k } => {
                if n1 != *k || n2 != 0 {
                    return None;
                }
                rank_subset(nc, &ones)?
            }
            Kind::OneSubsetRestTwoThree { k } => {
                if n1 != *k {
                    return None;
                }
                let inner = states.iter().filter(|&&s| s != 1).try_fold(0u64, |r, &s| r.checked_mul(2)?.checked_add(u64::from(s == 3)))?;
                mul_add(rank_subset(nc, &ones)?, pow(2, nc - k), inner)?
            }
            Kind::H4 => {
                if n1 != 2 || !(n2 == 2 || n2 == 3) {
                    return None;
                }
                let m = nc - 2;
                let (c2, c3) = (binomial(m, 2)?, binomial(m, 3)?);
                let inner = if n2 == 2 { rank_subset(m, &twos)? } else { c2.checked_add(rank_subset(m, &twos)?)? };
                mul_add(rank_subset(nc, &ones)?, c2.checked_add(c3), inner)?
            }
            Kind::Patterns(f) => {
                let p = f.position((n1, n2))?;
                let within = mul_add(rank_subset(nc, &ones)?, binomial(nc - n1, n2), rank_subset(nc - n1, &twos)?)?;
                f.start(p).checked_add(within)?
            }
        };
        (r < self.count).then_some(r)
    }
}
