//! Combination sets of contact states (SPEC §5) as lazy, indexable enumerations.
//!
//! A state is 1 (inside the friction cone), 2 (along the normal only) or 3 (detached).
//! Every set has a fixed enumeration order (it decides ties: the first best combination
//! wins) and a [`Cursor`] that can start at any index, so that the parallel search can split
//! a set into chunks without ever materialising it.

use std::fmt;

mod patterns;
mod rank;
pub use patterns::{profile_patterns, Pattern};

/// The heuristics of SPEC §5, and `Learned`: a pattern set given with the call.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Heuristic {
    Bf,
    H1,
    H2,
    H3,
    H4,
    /// A learned heuristic: the set of its patterns (not in [`Heuristic::ALL`], not parsed:
    /// it exists only with its patterns).
    Learned,
}

impl Heuristic {
    /// Every fixed heuristic, by name (the front end's vocabulary).
    pub const ALL: [Heuristic; 5] = [Heuristic::Bf, Heuristic::H1, Heuristic::H2, Heuristic::H3, Heuristic::H4];

    /// The heuristic of a name (case-insensitive).
    pub fn parse(s: &str) -> Option<Heuristic> {
        let s = s.to_ascii_lowercase();
        Self::ALL.into_iter().find(|h| h.name() == s)
    }
    pub fn name(&self) -> &'static str {
        match self {
            Heuristic::Bf => "bf",
            Heuristic::H1 => "h1",
            Heuristic::H2 => "h2",
            Heuristic::H3 => "h3",
            Heuristic::H4 => "h4",
            Heuristic::Learned => "learned",
        }
    }
}

impl fmt::Display for Heuristic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Binomial coefficient, `None` on overflow.
pub fn binomial(n: usize, k: usize) -> Option<u64> {
    if k > n {
        return Some(0);
    }
    let k = k.min(n - k);
    let mut r: u128 = 1;
    for i in 0..k {
        r = r * (n - i) as u128 / (i + 1) as u128;
        if r > u64::MAX as u128 {
            return None;
        }
    }
    Some(r as u64)
}

fn pow(b: u64, e: usize) -> Option<u64> {
    let mut r: u64 = 1;
    for _ in 0..e {
        r = r.checked_mul(b)?;
    }
    Some(r)
}

#[derive(Clone, Debug)]
enum Kind {
    /// Every free position runs over `alphabet` like an odometer (first free position
    /// slowest); the others keep `base`.
    Odometer { free: Vec<usize>, base: Vec<u8> },
    /// Exactly `k` contacts in state 1 (subsets in lexicographic order), the rest state 3.
    Subsets { k: usize },
    /// `k` contacts in state 1 (lexicographic), the others an odometer over (2, 3).
    OneSubsetRestTwoThree { k: usize },
    /// Two contacts in state 1 (lexicographic); inside, all 2-subsets then all 3-subsets
    /// of the remaining contacts in state 2; the rest state 3.
    H4,
    /// The fitted patterns, in order (see [`patterns`]).
    Patterns(patterns::Fitted),
}

/// A combination set for `nc` contacts.
#[derive(Clone, Debug)]
pub struct CombinationSet {
    nc: usize,
    kind: Kind,
    count: u64,
}

/// Sets whose size does not fit in 64 bits report this count (always over any limit).
pub const COUNT_OVERFLOW: u64 = u64::MAX;

impl CombinationSet {
    /// All of {1,2,3}^nc, contact 1 slowest, states in the order 1, 2, 3.
    pub fn bf(nc: usize) -> Self {
        Self::odometer(nc, (0..nc).collect(), vec![1; nc])
    }

    /// Pozzi's first heuristic: contacts flagged in `fixed_two` stay in state 2, the others
    /// enumerate {1,2,3} in BF order.
    pub fn h1(fixed_two: &[bool]) -> Self {
        let nc = fixed_two.len();
        let free = (0..nc).filter(|&i| !fixed_two[i]).collect();
        let base = fixed_two.iter().map(|&f| if f { 2 } else { 1 }).collect();
        Self::odometer(nc, free, base)
    }

    fn odometer(nc: usize, free: Vec<usize>, base: Vec<u8>) -> Self {
        let count = pow(3, free.len()).unwrap_or(COUNT_OVERFLOW);
        CombinationSet { nc, kind: Kind::Odometer { free, base }, count }
    }

    /// Exactly `kg` contacts in state 1, the rest detached: C(nc, kg).
    pub fn h2(nc: usize, kg: usize) -> Self {
        let count = binomial(nc, kg).unwrap_or(COUNT_OVERFLOW);
        CombinationSet { nc, kind: Kind::Subsets { k: kg }, count }
    }

    /// Exactly `kg` contacts in state 1, every other in 2 or 3: C(nc, kg) · 2^(nc-kg).
    pub fn h3(nc: usize, kg: usize) -> Self {
        let count = if kg > nc { 0 } else { binomial(nc, kg).and_then(|b| b.checked_mul(pow(2, nc - kg)?)).unwrap_or(COUNT_OVERFLOW) };
        CombinationSet { nc, kind: Kind::OneSubsetRestTwoThree { k: kg }, count }
    }

    /// Two contacts in state 1 and two or three in state 2 (BF when nc < 4):
    /// C(nc,2) · (C(nc-2,2) + C(nc-2,3)).
    pub fn h4(nc: usize) -> Self {
        if nc < 4 {
            return Self::bf(nc);
        }
        let count = (|| {
            let inner = binomial(nc - 2, 2)?.checked_add(binomial(nc - 2, 3)?)?;
            binomial(nc, 2)?.checked_mul(inner)
        })()
        .unwrap_or(COUNT_OVERFLOW);
        CombinationSet { nc, kind: Kind::H4, count }
    }

    /// The set of a heuristic that does not depend on the grasp (not H1); a learned one's is
    /// the set of `patterns`, BF when none fits `nc` (as H4's below 4 contacts).
    pub fn for_heuristic_with(h: Heuristic, nc: usize, kg: usize, patterns: &[Pattern]) -> Option<Self> {
        match h {
            Heuristic::Learned => Some(Some(Self::patterns(nc, patterns)).filter(|s| s.count() > 0).unwrap_or_else(|| Self::bf(nc))),
            _ => Self::for_heuristic(h, nc, kg),
        }
    }

    /// The set of a fixed heuristic that does not depend on the grasp (not H1, not learned).
    pub fn for_heuristic(h: Heuristic, nc: usize, kg: usize) -> Option<Self> {
        match h {
            Heuristic::Bf => Some(Self::bf(nc)),
            Heuristic::H1 | Heuristic::Learned => None,
            Heuristic::H2 => Some(Self::h2(nc, kg)),
            Heuristic::H3 => Some(Self::h3(nc, kg)),
            Heuristic::H4 => Some(Self::h4(nc)),
        }
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn nc(&self) -> usize {
        self.nc
    }

    /// A cursor on combination `start` (`start < count`).
    pub fn cursor(&self, start: u64) -> Cursor<'_> {
        let mut c = Cursor { set: self, states: vec![3; self.nc], a: Vec::new(), b: Vec::new(), rest: Vec::new(), phase: 0 };
        c.seek(start);
        c
    }
}

/// A position in a [`CombinationSet`]; `states()` is the current combination.
pub struct Cursor<'s> {
    set: &'s CombinationSet,
    states: Vec<u8>,
    /// odometer digits (0..3 / 0..2) or the outer subset
    a: Vec<usize>,
    /// inner subset (H4, patterns: the state-2 subset of `rest`)
    b: Vec<usize>,
    /// contacts not in the outer subset
    rest: Vec<usize>,
    /// H4: size of the inner subset (2 or 3); patterns: the current pattern
    phase: usize,
}

/// Unrank the `idx`-th k-subset of 0..n in lexicographic order.
fn unrank_subset(n: usize, k: usize, mut idx: u64, out: &mut Vec<usize>) {
    out.clear();
    let mut x = 0;
    for i in 0..k {
        loop {
            let c = binomial(n - x - 1, k - i - 1).unwrap_or(u64::MAX);
            if idx < c {
                break;
            }
            idx -= c;
            x += 1;
        }
        out.push(x);
        x += 1;
    }
}

/// Next k-subset of 0..n in lexicographic order; false when `s` was the last.
fn next_subset(n: usize, s: &mut [usize]) -> bool {
    let k = s.len();
    let mut i = k;
    while i > 0 {
        i -= 1;
        if s[i] < n - k + i {
            s[i] += 1;
            for j in (i + 1)..k {
                s[j] = s[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

impl<'s> Cursor<'s> {
    pub fn states(&self) -> &[u8] {
        &self.states
    }

    fn rebuild_rest(&mut self) {
        let nc = self.set.nc;
        self.rest.clear();
        let mut j = 0;
        for i in 0..nc {
            if j < self.a.len() && self.a[j] == i {
                j += 1;
            } else {
                self.rest.push(i);
            }
        }
    }

    fn write_states(&mut self) {
        let set = self.set;
        match &set.kind {
            Kind::Odometer { free, base } => {
                self.states.copy_from_slice(base);
                for (d, &p) in self.a.iter().zip(free) {
                    self.states[p] = *d as u8 + 1;
                }
            }
            Kind::Subsets { .. } => {
                self.states.fill(3);
                for &i in &self.a {
                    self.states[i] = 1;
                }
            }
            Kind::OneSubsetRestTwoThree { .. } => {
                for &i in &self.a {
                    self.states[i] = 1;
                }
                for (d, &p) in self.b.iter().zip(&self.rest) {
                    self.states[p] = *d as u8 + 2;
                }
            }
            Kind::H4 | Kind::Patterns(_) => {
                self.states.fill(3);
                for &i in &self.a {
                    self.states[i] = 1;
                }
                for &j in &self.b {
                    self.states[self.rest[j]] = 2;
                }
            }
        }
    }

    /// Move to combination `idx` of the set.
    pub fn seek(&mut self, mut idx: u64) {
        let set = self.set;
        let nc = set.nc;
        match &set.kind {
            Kind::Odometer { free, .. } => {
                self.a = vec![0; free.len()];
                for d in self.a.iter_mut().rev() {
                    *d = (idx % 3) as usize;
                    idx /= 3;
                }
            }
            Kind::Subsets { k } => unrank_subset(nc, *k, idx, &mut self.a),
            Kind::OneSubsetRestTwoThree { k } => {
                let inner = 1u64 << (nc - k);
                unrank_subset(nc, *k, idx / inner, &mut self.a);
                self.rebuild_rest();
                let mut r = idx % inner;
                self.b = vec![0; nc - k];
                for d in self.b.iter_mut().rev() {
                    *d = (r & 1) as usize;
                    r >>= 1;
                }
            }
            Kind::H4 => {
                let m = nc - 2;
                let (c2, c3) = (binomial(m, 2).unwrap(), binomial(m, 3).unwrap());
                unrank_subset(nc, 2, idx / (c2 + c3), &mut self.a);
                self.rebuild_rest();
                let r = idx % (c2 + c3);
                if r < c2 {
                    self.phase = 2;
                    unrank_subset(m, 2, r, &mut self.b);
                } else {
                    self.phase = 3;
                    unrank_subset(m, 3, r - c2, &mut self.b);
                }
            }
            Kind::Patterns(f) => self.seek_pattern(f, idx),
        }
        self.write_states();
    }

    /// Step to the next combination; false after the last one.
    pub fn advance(&mut self) -> bool {
        let set = self.set;
        let nc = set.nc;
        let more = match &set.kind {
            Kind::Odometer { .. } => odometer_step(&mut self.a, 3),
            Kind::Subsets { .. } => next_subset(nc, &mut self.a),
            Kind::OneSubsetRestTwoThree { .. } => {
                if odometer_step(&mut self.b, 2) {
                    true
                } else if next_subset(nc, &mut self.a) {
                    self.rebuild_rest();
                    self.b.iter_mut().for_each(|d| *d = 0);
                    true
                } else {
                    false
                }
            }
            Kind::H4 => {
                let m = nc - 2;
                if next_subset(m, &mut self.b) {
                    true
                } else if self.phase == 2 && m >= 3 {
                    self.phase = 3;
                    self.b.clear();
                    self.b.extend_from_slice(&[0, 1, 2]);
                    true
                } else if next_subset(nc, &mut self.a) {
                    self.rebuild_rest();
                    self.phase = 2;
                    self.b.clear();
                    self.b.extend_from_slice(&[0, 1]);
                    true
                } else {
                    false
                }
            }
            Kind::Patterns(f) => self.advance_pattern(f),
        };
        if more {
            self.write_states();
        }
        more
    }
}

/// Increment an odometer (last digit fastest); false when it wraps around.
fn odometer_step(d: &mut [usize], base: usize) -> bool {
    for x in d.iter_mut().rev() {
        *x += 1;
        if *x < base {
            return true;
        }
        *x = 0;
    }
    false
}

/// H1's angular margin (1°, SPEC §5).
pub const H1_MARGIN: f64 = std::f64::consts::PI / 180.0;

/// H1's rule (SPEC §5): a contact is fixed to state 2 when its force at the SynGrasp-index
/// optimum of the all-state-1 combination is within [`H1_MARGIN`] of its normal or of the
/// friction cone's surface (half-angle atan mu). A zero force fixes nothing.
pub fn h1_fixes(force: &nalgebra::Vector3<f64>, normal: &nalgebra::Vector3<f64>, mu: f64) -> bool {
    let nr = force.norm();
    if !(nr > 0.0) {
        return false;
    }
    let angle = (force.dot(normal) / nr).clamp(-1.0, 1.0).acos();
    angle < H1_MARGIN || angle > mu.atan() - H1_MARGIN
}

/// States as a digit string (`"1123"`).
pub fn states_string(s: &[u8]) -> String {
    s.iter().map(|&d| (b'0' + d) as char).collect()
}
