//! Scoring one grasp: its PCR (SPEC §4c), the combination set of a heuristic (H1's depends on
//! the PCR optimum), the combination limit and the search. [`Scorer`] is the one pipeline that
//! `pgr evaluate` (through [`crate::batch`]), grasp execution and the pose grid all use.

use crate::control::Control;
use crate::grasp::Grasp;
use crate::local;
use crate::objective::{syngrasp, Quality};
use crate::quasistatic::{Forces, GraspTerms};
use crate::search::{self, evaluate_combination, Cancelled, Eval, Outcome, Scratch, Span};
use crate::settings::Settings;
use crate::states::{h1_fixes, profile_patterns, CombinationSet, Heuristic, Pattern};
use nalgebra::Vector3;

/// The PCR (quality of the all-state-1 combination) and, for H1, which contacts the PCR
/// optimum fixes to state 2.
pub struct Pcr {
    pub value: f64,
    pub h1_fixed: Vec<bool>,
}

/// Why a grasp was not scored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScoreError {
    /// The heuristic's set is larger than the allowed number of combinations.
    Limit {
        heuristic: Heuristic,
        count: u64,
        limit: u64,
    },
    Cancelled,
}

impl From<Cancelled> for ScoreError {
    fn from(_: Cancelled) -> Self {
        ScoreError::Cancelled
    }
}

/// A grasp ready to be scored: its quasistatic terms and its PCR.
pub struct Scorer<'g> {
    pub terms: GraspTerms<'g>,
    pub pcr: Pcr,
    /// seconds the PCR took (part of H1's time)
    pub pcr_seconds: f64,
}

impl<'g> Scorer<'g> {
    pub fn new(grasp: &'g Grasp, settings: &Settings) -> Self {
        let t = std::time::Instant::now();
        let terms = GraspTerms::new(grasp, settings.frame);
        let pcr = pcr(&terms, settings);
        Scorer { terms, pcr, pcr_seconds: t.elapsed().as_secs_f64() }
    }

    /// The combination set of heuristic `h` for this grasp.
    pub fn set(&self, h: Heuristic, kg: usize) -> CombinationSet {
        self.set_with(h, kg, &[])
    }

    /// The combination set of heuristic `h` for this grasp, a learned one's from `patterns`.
    pub fn set_with(&self, h: Heuristic, kg: usize, patterns: &[Pattern]) -> CombinationSet {
        let nc = self.terms.grasp.nc;
        match h {
            Heuristic::H1 => CombinationSet::h1(&self.pcr.h1_fixed),
            _ => CombinationSet::for_heuristic_with(h, nc, kg, patterns).expect("set of a grasp-independent heuristic"),
        }
    }

    /// PGR and arg-max over the set of `h`, refused above `limit` combinations.
    pub fn score(&self, h: Heuristic, settings: &Settings, limit: u64, control: &Control) -> Result<Outcome, ScoreError> {
        self.score_with(h, &[], settings, limit, control)
    }

    /// [`Scorer::score`] with the patterns of a learned heuristic.
    pub fn score_with(&self, h: Heuristic, patterns: &[Pattern], settings: &Settings, limit: u64, control: &Control) -> Result<Outcome, ScoreError> {
        let set = self.set_with(h, settings.kg, patterns);
        self.search_set(h, &set, settings, limit, control)
    }

    /// The search over `set` (the set of `h`) within the settings' budget, refused when it
    /// would enumerate more than `limit` combinations.
    pub fn search_set(&self, h: Heuristic, set: &CombinationSet, settings: &Settings, limit: u64, control: &Control) -> Result<Outcome, ScoreError> {
        let n = settings.budget.enumerated(set.count(), set.nc());
        check_limit(h, n, limit)?;
        Ok(self.search_counted(h, set, n, settings, control)?)
    }

    /// The search over the first `n` combinations of `set` (the set of `h`), then the local
    /// search of the settings from its best ([`crate::local`]; not after BF).
    pub fn search_counted(&self, h: Heuristic, set: &CombinationSet, n: u64, settings: &Settings, control: &Control) -> Result<Outcome, Cancelled> {
        let out = search::search_prefix(&self.terms, set, n, settings, control)?;
        match local::planned(settings.local, h, set.nc(), n) {
            0 => Ok(out),
            cap => local::refine(&self.terms, out, cap, settings, control),
        }
    }

    /// The pattern profile of the grasp: the best quality over each pattern's set, for every
    /// pattern (n1, n2, nc − n1 − n2) in [`profile_patterns`] order, NaN where no combination
    /// of the pattern is admissible (or every one failed). The pattern sets partition BF's, so
    /// this costs one BF (the settings' budget does not apply).
    pub fn profile(&self, settings: &Settings, control: &Control) -> Result<Vec<f64>, Cancelled> {
        let nc = self.terms.grasp.nc;
        profile_patterns(nc)
            .map(|p| {
                let set = CombinationSet::patterns(nc, &[p]);
                search::search(&self.terms, &set, settings, control).map(|o| if o.best.is_some() { o.pgr } else { f64::NAN })
            })
            .collect()
    }

    /// The search of the combinations `range` of the set of `h` (clamped to the set; refused
    /// above `limit` combinations) and the set's size: one range of a split search, whose spans
    /// merge ([`Span::merge`]) into [`Scorer::score_with`]'s outcome whatever the split.
    pub fn score_span(
        &self,
        h: Heuristic,
        patterns: &[Pattern],
        settings: &Settings,
        limit: u64,
        range: std::ops::Range<u64>,
        control: &Control,
    ) -> Result<(Span, u64), ScoreError> {
        let set = self.set_with(h, settings.kg, patterns);
        check_limit(h, set.count(), limit)?;
        let partial = search::search_span(&self.terms, &set, range.start, range.end, settings, control)?;
        Ok((Span { best: search::best_states(&set, &partial), partial }, set.count()))
    }
}

/// Refuse a set larger than `limit`.
pub fn check_limit(heuristic: Heuristic, count: u64, limit: u64) -> Result<(), ScoreError> {
    if count > limit {
        return Err(ScoreError::Limit { heuristic, count, limit });
    }
    Ok(())
}

/// PGR of one grasp for one heuristic (PCR, set, limit, search).
pub fn score_grasp(grasp: &Grasp, h: Heuristic, patterns: &[Pattern], settings: &Settings, limit: u64, control: &Control) -> Result<Outcome, ScoreError> {
    Scorer::new(grasp, settings).score_with(h, patterns, settings, limit, control)
}

/// The PCR and H1's fixed contacts (SPEC §4c, §5).
pub fn pcr(terms: &GraspTerms<'_>, settings: &Settings) -> Pcr {
    let g = terms.grasp;
    let ones = vec![1u8; g.nc];
    let mut s = Scratch::new(terms);
    let value = match evaluate_combination(terms, &ones, settings, &mut s) {
        Eval::Value(v) => v,
        _ => settings.objective.empty_value(),
    };
    // H1 uses the SynGrasp-index optimum of the PCR combination, whatever the objective.
    let mut h1_fixed = vec![false; g.nc];
    if s.forces.forces(terms, &ones) == Forces::Ready {
        let map = s.forces.force_map();
        if let Quality::Value(_) = syngrasp::newton(g, &map, &mut s.objective.newton, &settings.minimiser.newton) {
            let y = &s.objective.newton.y;
            for kc in map.kept {
                let mut l = Vector3::new(map.lam0[kc.row], map.lam0[kc.row + 1], map.lam0[kc.row + 2]);
                for c in 0..map.r {
                    for a in 0..3 {
                        l[a] += map.e(kc.row + a, c) * y[c];
                    }
                }
                h1_fixed[kc.contact] = h1_fixes(&l, &g.normals[kc.contact], g.mu);
            }
        }
    }
    Pcr { value, h1_fixed }
}
