//! A heuristic as the calls take it: a set's name (`"bf"`, `"h1"` .. `"h4"`), or a spec
//! `{"kind": NAME, "label": str, "patterns": [(n1, n2, n3), ...]}`: kind `"learned"` with its
//! patterns (a learned heuristic), or a set's name; the label names its rows and its errors
//! (default: the kind).

use super::convert;
use super::errors::{located, option_error};
use crate::error::{FieldError, Input};
use crate::states::{Heuristic, Pattern};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// A learned heuristic's pattern: (n1, n2, n3), at most one `None`, the rest (`(n1, n2, None)`:
/// the rest detached).
pub(super) type PatternTriple = (Option<usize>, Option<usize>, Option<usize>);

/// One heuristic of a call: the core's, its patterns (a learned one's) and its label.
pub(super) struct HeuristicArg {
    pub heuristic: Heuristic,
    pub patterns: Vec<Pattern>,
    pub label: String,
}

/// The heuristics of a call: the core's, the patterns of each learned one (in their order) and
/// each one's label (by position).
pub(super) struct Heuristics {
    pub hs: Vec<Heuristic>,
    pub patterns: Vec<Vec<Pattern>>,
    pub labels: Vec<String>,
}

const SPEC_KEYS: [&str; 3] = ["kind", "label", "patterns"];

fn refuse(msg: impl Into<String>) -> FieldError {
    FieldError::new("heuristic", msg)
}

/// One heuristic (a name or a spec); an InputError (input "options", field "heuristic") naming
/// what is wrong.
pub(super) fn heuristic(py: Python<'_>, item: &Bound<'_, PyAny>) -> PyResult<HeuristicArg> {
    parse(item).map_err(located(py, Input::Options))
}

fn parse(item: &Bound<'_, PyAny>) -> Result<HeuristicArg, FieldError> {
    let learned = Heuristic::Learned.name();
    if let Ok(name) = item.downcast::<PyString>() {
        let name = name.to_string();
        if name == learned {
            return Err(refuse(format!("a learned heuristic is a spec {{\"kind\": \"{}\", \"label\": ..., \"patterns\": [...]}}, not a name", learned)));
        }
        let h = convert::heuristic(&name)?;
        return Ok(HeuristicArg { heuristic: h, patterns: Vec::new(), label: name });
    }
    let Ok(d) = item.downcast::<PyDict>() else {
        return Err(refuse("a heuristic is a set's name or a spec {kind, label, patterns}"));
    };
    for k in d.keys() {
        let k: String = k.extract().map_err(|_| refuse("a spec's keys are strings"))?;
        if !SPEC_KEYS.contains(&k.as_str()) {
            return Err(refuse(format!("unknown key '{}' of a heuristic spec (it takes {})", k, SPEC_KEYS.join(", "))));
        }
    }
    let get = |k: &str| d.get_item(k).ok().flatten().filter(|v| !v.is_none());
    let kind: String = get("kind").ok_or_else(|| refuse("a heuristic spec needs its 'kind'"))?.extract().map_err(|_| refuse("a spec's 'kind' is a string"))?;
    let label: String = match get("label") {
        Some(l) => l.extract().map_err(|_| refuse("a spec's 'label' is a string"))?,
        None => kind.clone(),
    };
    if kind != learned {
        if get("patterns").is_some() {
            return Err(refuse(format!("patterns are for the kind '{}', not '{}'", learned, kind)));
        }
        return Ok(HeuristicArg { heuristic: convert::heuristic(&kind)?, patterns: Vec::new(), label });
    }
    let triples: Vec<PatternTriple> = get("patterns")
        .ok_or_else(|| refuse(format!("the learned heuristic '{}' needs its 'patterns'", label)))?
        .extract()
        .map_err(|_| refuse(format!("the patterns of '{}' are a list of (n1, n2, n3), at most one None", label)))?;
    let patterns = triples.into_iter().map(pattern).collect::<Result<_, _>>()?;
    Ok(HeuristicArg { heuristic: Heuristic::Learned, patterns, label })
}

/// The pattern of a triple; refused, naming it, when more than one count is the rest.
fn pattern((n1, n2, n3): PatternTriple) -> Result<Pattern, FieldError> {
    Pattern::new(n1, n2, n3).ok_or_else(|| {
        let shown = [n1, n2, n3].map(|n| n.map_or("None".to_string(), |n| n.to_string())).join(", ");
        FieldError::new("patterns", format!("pattern ({}) has more than one count None (the rest): at most one", shown))
    })
}

/// The heuristics of a multi-heuristic call (at least one).
pub(super) fn heuristics(py: Python<'_>, items: &[Bound<'_, PyAny>]) -> PyResult<Heuristics> {
    if items.is_empty() {
        return Err(option_error(py, "heuristic", "no heuristic given"));
    }
    let mut out = Heuristics { hs: Vec::new(), patterns: Vec::new(), labels: Vec::new() };
    for item in items {
        let h = heuristic(py, item)?;
        if h.heuristic == Heuristic::Learned {
            out.patterns.push(h.patterns);
        }
        out.hs.push(h.heuristic);
        out.labels.push(h.label);
    }
    Ok(out)
}

/// The heuristic of a single-heuristic call (`None`: bf).
pub(super) fn heuristic_or_bf(py: Python<'_>, item: Option<&Bound<'_, PyAny>>) -> PyResult<HeuristicArg> {
    match item.filter(|h| !h.is_none()) {
        Some(h) => heuristic(py, h),
        None => Ok(HeuristicArg { heuristic: Heuristic::Bf, patterns: Vec::new(), label: Heuristic::Bf.name().to_string() }),
    }
}

/// A pattern fitted to `nc` contacts: `(n1, n2, count)`, its state-1 and state-2 counts and
/// its C(nc, n1) · C(nc − n1, n2) combinations; `None` when it does not fit (the learner's
/// costs and coverage, by the rule the sets use).
#[pyfunction]
fn pattern_fit(py: Python<'_>, pattern: PatternTriple, nc: usize) -> PyResult<Option<(usize, usize, u64)>> {
    super::run::guarded(|| {
        let p = self::pattern(pattern).map_err(located(py, Input::Options))?;
        Ok(p.fit(nc).map(|(n1, n2)| (n1, n2, p.count(nc))))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(pattern_fit, m)?)?;
    Ok(())
}
