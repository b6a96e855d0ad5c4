//! The combination sets of SPEC §5: counts, rules, seeking, the reference order.

use pgr::states::{binomial, states_string, CombinationSet, Pattern, COUNT_OVERFLOW};
use std::collections::HashSet;

fn all(set: &CombinationSet) -> Vec<String> {
    let mut out = vec![];
    if set.count() == 0 {
        return out;
    }
    let mut c = set.cursor(0);
    loop {
        out.push(states_string(c.states()));
        if !c.advance() {
            break;
        }
    }
    out
}

fn check(set: &CombinationSet, expected: u64, rule: impl Fn(&str) -> bool) {
    let v = all(set);
    assert_eq!(v.len() as u64, expected);
    assert_eq!(set.count(), expected);
    assert_eq!(set.nc(), v.first().map_or(set.nc(), |s| s.len()));
    let uniq: HashSet<_> = v.iter().collect();
    assert_eq!(uniq.len(), v.len(), "duplicates");
    for (i, s) in v.iter().enumerate() {
        assert!(rule(s), "{} breaks the rule", s);
        // seeking gives the same combination as stepping
        assert_eq!(&states_string(set.cursor(i as u64).states()), s);
        // and ranking is the inverse of both
        assert_eq!(set.rank(&digits(s)), Some(i as u64), "rank of {}", s);
    }
    // every other combination of {1,2,3}^nc has no rank
    let held: HashSet<&str> = v.iter().map(|s| s.as_str()).collect();
    let nc = set.nc();
    let mut ranked = 0u64;
    for code in 0..3u64.pow(nc as u32) {
        let s: String = (0..nc).map(|i| (b'1' + (code / 3u64.pow((nc - 1 - i) as u32) % 3) as u8) as char).collect();
        let r = set.rank(&digits(&s));
        assert_eq!(r.is_some(), held.contains(s.as_str()), "{}", s);
        ranked += r.is_some() as u64;
    }
    assert_eq!(ranked, expected);
    assert_eq!(set.rank(&vec![1; nc + 1]), None);
    if nc > 0 {
        assert_eq!(set.rank(&vec![0; nc]), None);
    }
}

fn digits(s: &str) -> Vec<u8> {
    s.bytes().map(|b| b - b'0').collect()
}

fn n_of(s: &str, d: char) -> usize {
    s.chars().filter(|&c| c == d).count()
}

#[test]
fn counts_and_rules_for_1_to_9_contacts() {
    for nc in 1..=9usize {
        check(&CombinationSet::bf(nc), 3u64.pow(nc as u32), |_| true);
        assert_eq!(CombinationSet::bf(nc).nc(), nc);
        check(&CombinationSet::h2(nc, 3), binomial(nc, 3).unwrap(), |s| n_of(s, '1') == 3 && n_of(s, '3') == nc - 3);
        let h3 = if nc >= 3 { binomial(nc, 3).unwrap() << (nc - 3) } else { 0 };
        check(&CombinationSet::h3(nc, 3), h3, |s| n_of(s, '1') == 3);
        if nc >= 4 {
            let h4 = binomial(nc, 2).unwrap() * (binomial(nc - 2, 2).unwrap() + binomial(nc - 2, 3).unwrap());
            check(&CombinationSet::h4(nc), h4, |s| n_of(s, '1') == 2 && (2..=3).contains(&n_of(s, '2')));
        } else {
            assert_eq!(CombinationSet::h4(nc).count(), 3u64.pow(nc as u32));
        }
    }
}

#[test]
fn enumeration_order_is_the_reference_order() {
    let bf = all(&CombinationSet::bf(2));
    assert_eq!(bf, ["11", "12", "13", "21", "22", "23", "31", "32", "33"]);
    assert_eq!(all(&CombinationSet::h2(4, 3)), ["1113", "1131", "1311", "3111"]);
    assert_eq!(&all(&CombinationSet::h3(4, 3))[..4], ["1112", "1113", "1121", "1131"]);
    assert_eq!(&all(&CombinationSet::h4(5))[..5], ["11223", "11232", "11322", "11222", "12123"]);
    let h1 = all(&CombinationSet::h1(&[false, true, false]));
    assert_eq!(&h1[..4], ["121", "122", "123", "221"]);
    for fixed in [[false, true, false, false, true], [true; 5], [false; 5]] {
        let n = 3u64.pow(fixed.iter().filter(|&&f| !f).count() as u32);
        check(&CombinationSet::h1(&fixed), n, |s| s.bytes().zip(fixed).all(|(c, f)| !f || c == b'2'));
    }
}

#[test]
fn counts_up_to_13_contacts() {
    assert_eq!(CombinationSet::bf(13).count(), 1_594_323);
    assert_eq!(CombinationSet::h3(13, 3).count(), 286 * 1024);
    assert_eq!(CombinationSet::h4(13).count(), 78 * (55 + 165));
    assert_eq!(CombinationSet::bf(41).count(), COUNT_OVERFLOW);
}

/// The pattern families of these tests: with the rest in each state, exact, repeated and
/// unfitting ones.
fn families() -> Vec<Vec<Pattern>> {
    let exact = Pattern::exact;
    let sliding = |n1, n3| Pattern { n1: Some(n1), n2: None, n3: Some(n3) };
    let sticking = |n2, n3| Pattern { n1: None, n2: Some(n2), n3: Some(n3) };
    vec![
        vec![Pattern::rest(2, 2), Pattern::rest(2, 3)],
        vec![Pattern::rest(3, 0), Pattern::rest(0, 0), exact(1, 2, 3), Pattern::rest(2, 2), Pattern::rest(9, 9)],
        // (2, 2, rest) and (2, 2, nc-4) coincide at every nc: the second is skipped
        vec![Pattern::rest(2, 2), exact(2, 2, 1), exact(2, 2, 2), Pattern::rest(2, 2), Pattern::rest(1, 4)],
        vec![Pattern::rest(0, 5), exact(0, 0, 6), Pattern::rest(4, 1)],
        // the rest sliding or sticking; (2, rest, 3) and (2, 2, rest) coincide at nc = 7
        vec![sliding(2, 3), sliding(2, 4), Pattern::rest(2, 2), sticking(0, 3), sliding(0, 0)],
        vec![sticking(2, 1), exact(1, 2, 1), sliding(1, 1), sticking(0, 0), sticking(9, 0)],
    ]
}

/// (n1, n2, n3) of a pattern at `nc` contacts, computed independently of `Pattern::fit`.
fn counts_at(p: &Pattern, nc: usize) -> Option<(usize, usize, usize)> {
    let given: usize = [p.n1, p.n2, p.n3].iter().flatten().sum();
    let rest = nc.checked_sub(given)?;
    let (n1, n2, n3) = (p.n1.unwrap_or(rest), p.n2.unwrap_or(rest), p.n3.unwrap_or(rest));
    let rests = [p.n1, p.n2, p.n3].iter().filter(|n| n.is_none()).count();
    (rests <= 1 && n1 + n2 + n3 == nc).then_some((n1, n2, n3))
}

/// Σ C(nc, n1) · C(nc − n1, n2) over the distinct fitting (n1, n2), computed independently.
fn formula(nc: usize, family: &[Pattern]) -> u64 {
    let mut seen = HashSet::new();
    family
        .iter()
        .filter_map(|p| counts_at(p, nc))
        .filter(|&(n1, n2, _)| seen.insert((n1, n2)))
        .map(|(n1, n2, _)| binomial(nc, n1).unwrap() * binomial(nc - n1, n2).unwrap())
        .sum()
}

#[test]
fn pattern_sets_count_seek_and_keep_their_patterns_for_1_to_9_contacts() {
    for family in families() {
        for nc in 1..=9usize {
            let set = CombinationSet::patterns(nc, &family);
            let of = |s: &str| Some((n_of(s, '1'), n_of(s, '2'), n_of(s, '3')));
            let fits = |s: &str| family.iter().any(|p| counts_at(p, nc) == of(s));
            check(&set, formula(nc, &family), fits);
            // patterns in the given order: each combination's pattern comes no earlier than the last
            let first_of = |s: &str| family.iter().position(|p| counts_at(p, nc) == of(s)).unwrap();
            let order: Vec<usize> = all(&set).iter().map(|s| first_of(s)).collect();
            assert!(order.windows(2).all(|w| w[0] <= w[1]), "nc {}: patterns out of order", nc);
        }
    }
}

#[test]
fn h4_is_the_pattern_family_two_sticking_two_or_three_sliding() {
    for nc in 4..=9usize {
        let family = CombinationSet::patterns(nc, &[Pattern::rest(2, 2), Pattern::rest(2, 3)]);
        let h4 = CombinationSet::h4(nc);
        assert_eq!(family.count(), h4.count());
        let a: HashSet<String> = all(&family).into_iter().collect();
        let b: HashSet<String> = all(&h4).into_iter().collect();
        assert_eq!(a, b, "nc {}", nc);
    }
}

#[test]
fn pattern_sets_order_within_a_pattern_and_at_13_contacts() {
    // state-1 subset slowest, then the state-2 subset of the remaining contacts, lexicographic
    assert_eq!(all(&CombinationSet::patterns(3, &[Pattern::rest(1, 1)])), ["123", "132", "213", "312", "231", "321"]);
    let set = CombinationSet::patterns(13, &[Pattern::rest(2, 3), Pattern::rest(2, 2)]);
    assert_eq!(set.count(), CombinationSet::h4(13).count());
    assert_eq!(states_string(set.cursor(0).states()), "1122233333333");
    assert_eq!(states_string(set.cursor(set.count() - 1).states()), "3333333332211");
    assert_eq!(CombinationSet::patterns(5, &[Pattern::rest(3, 3)]).count(), 0);
    assert_eq!(CombinationSet::patterns(60, &[Pattern::rest(20, 20)]).count(), COUNT_OVERFLOW);
}

/// The heuristic names of SPEC §5 (the front end's vocabulary), case-insensitive.
#[test]
fn heuristic_names_are_the_specs() {
    use pgr::states::Heuristic;
    let names: Vec<String> = Heuristic::ALL.iter().map(|h| h.to_string()).collect();
    assert_eq!(names, ["bf", "h1", "h2", "h3", "h4"]);
    for h in Heuristic::ALL {
        assert_eq!(h.to_string(), h.name());
        assert_eq!(Heuristic::parse(h.name()), Some(h));
        assert_eq!(Heuristic::parse(&h.name().to_uppercase()), Some(h));
    }
    for bad in ["", "h5", "b", "bf ", "xyzzy"] {
        assert_eq!(Heuristic::parse(bad), None, "{:?}", bad);
    }
}

/// `binomial` against Pascal's triangle (an independent computation in u128): `None` exactly
/// when C(n, k) does not fit in 64 bits, also when k > n/2 (the product is run with the smaller
/// of k, n - k: the larger would overflow in between, C(68, 34) > 2^64 > C(68, 66)).
#[test]
fn binomial_is_pascals_triangle() {
    let mut row: Vec<u128> = vec![1];
    for n in 0..=130usize {
        for k in 0..=n + 2 {
            let want = row.get(k).map_or(Some(0), |&c| u64::try_from(c).ok());
            assert_eq!(binomial(n, k), want, "C({}, {})", n, k);
        }
        let mut next = vec![1u128; n + 2];
        for k in 1..=n {
            next[k] = row[k - 1] + row[k];
        }
        row = next;
    }
    assert_eq!(binomial(68, 66), Some(2278));
    // the largest value that fits is not an overflow
    assert_eq!(binomial(u64::MAX as usize, 1), Some(u64::MAX));
    assert_eq!(binomial(u64::MAX as usize, u64::MAX as usize - 1), Some(u64::MAX));
}

/// H1's rule (SPEC §5): fixed to state 2 when the force is within 1° of the normal or within
/// 1° of the cone surface (angle from the normal > atan(mu) − 1°); a zero force fixes nothing.
#[test]
fn h1_rule_is_the_specs() {
    use nalgebra::Vector3;
    use pgr::states::{h1_fixes, H1_MARGIN};
    assert!((H1_MARGIN.to_degrees() - 1.0).abs() < 1e-12);
    let normal = Vector3::new(0.0, 0.0, 1.0);
    // a force at `deg` degrees from the normal, of magnitude 5
    let at = |deg: f64| {
        let t = deg.to_radians();
        Vector3::new(5.0 * t.sin(), 0.0, 5.0 * t.cos())
    };
    let mu: f64 = 0.8; // cone half-angle atan(0.8) = 38.66°
    let surface = mu.atan().to_degrees();
    for (deg, fixed) in [
        (0.0, true),
        (0.5, true),
        (0.99, true),
        (1.01, false),
        (10.0, false),
        (surface - 1.01, false),
        (surface - 0.99, true),
        (surface, true),
        (60.0, true),
        (180.0, true),
    ] {
        assert_eq!(h1_fixes(&at(deg), &normal, mu), fixed, "{} degrees", deg);
    }
    assert!(!h1_fixes(&Vector3::zeros(), &normal, mu));
    assert!(!h1_fixes(&Vector3::new(f64::NAN, 0.0, 1.0), &normal, mu));
    // a wider cone moves the surface band, not the normal one
    assert!(!h1_fixes(&at(38.5), &normal, 1.5) && h1_fixes(&at(55.5), &normal, 1.5));
}

/// The numbers of contacts per state (n1, n2, n3) of every combination of {1,2,3}^nc, with how
/// many combinations have each, counted one combination at a time.
fn state_counts(nc: usize) -> std::collections::BTreeMap<(usize, usize, usize), u64> {
    let mut m = std::collections::BTreeMap::new();
    for code in 0..3u64.pow(nc as u32) {
        let mut c = [0usize; 3];
        let mut x = code;
        for _ in 0..nc {
            c[(x % 3) as usize] += 1;
            x /= 3;
        }
        *m.entry((c[0], c[1], c[2])).or_insert(0) += 1;
    }
    m
}

/// `Pattern::count` and the profile's patterns (the results' `pattern_pgr` order) against a
/// count of the combinations themselves: the profile holds every (n1, n2, n3) some
/// combination has, once, ordered by n1 then n2; a pattern's count is how many combinations
/// have its numbers (0 when none has), for exact and rest-detached patterns.
#[test]
fn pattern_counts_and_the_profile_are_the_combinations_by_state_counts() {
    use pgr::states::profile_patterns;
    for nc in 0..=8usize {
        let counts = state_counts(nc);
        let exact = |p: Pattern| Some((p.n1?, p.n2?, p.n3?));
        let profile: Vec<(usize, usize, usize)> = profile_patterns(nc).map(|p| exact(p).expect("profile patterns are exact")).collect();
        // a BTreeMap's keys are sorted by (n1, n2, n3), and n3 follows from (n1, n2)
        assert_eq!(profile, counts.keys().copied().collect::<Vec<_>>(), "nc {}", nc);
        assert_eq!(profile.len(), (nc + 1) * (nc + 2) / 2);
        for n1 in 0..=nc + 1 {
            for n2 in 0..=nc + 1 {
                for n3 in 0..=nc + 1 {
                    let want = counts.get(&(n1, n2, n3)).copied().unwrap_or(0);
                    assert_eq!(Pattern::exact(n1, n2, n3).count(nc), want, "({}, {}, {}) of {}", n1, n2, n3, nc);
                }
                let rest: u64 = counts.iter().filter(|(k, _)| k.0 == n1 && k.1 == n2).map(|(_, v)| v).sum();
                assert_eq!(Pattern::rest(n1, n2).count(nc), rest, "({}, {}, rest) of {}", n1, n2, nc);
                // the same two numbers with the rest sliding, (n1, rest, n3 = n2), and sticking,
                // (rest, n2 = n1, n3 = n2)
                let sliding: u64 = counts.iter().filter(|(k, _)| k.0 == n1 && k.2 == n2).map(|(_, v)| v).sum();
                assert_eq!(Pattern { n1: Some(n1), n2: None, n3: Some(n2) }.count(nc), sliding, "({}, rest, {}) of {}", n1, n2, nc);
                let sticking: u64 = counts.iter().filter(|(k, _)| k.1 == n1 && k.2 == n2).map(|(_, v)| v).sum();
                assert_eq!(Pattern { n1: None, n2: Some(n1), n3: Some(n2) }.count(nc), sticking, "(rest, {}, {}) of {}", n1, n2, nc);
            }
        }
    }
    assert_eq!(Pattern::rest(usize::MAX, 1).count(3), 0, "n1 + n2 overflows: does not fit");
    assert_eq!(Pattern::exact(1, 1, usize::MAX).count(3), 0);
    assert_eq!(Pattern { n1: Some(usize::MAX), n2: None, n3: Some(1) }.count(3), 0);
    assert_eq!(Pattern { n1: None, n2: None, n3: Some(1) }.count(3), 0, "two rests: fits no nc");
    assert_eq!(Pattern::new(None, None, Some(1)), None);
    assert_eq!(Pattern::new(Some(2), None, Some(3)), Some(Pattern { n1: Some(2), n2: None, n3: Some(3) }));
}

/// A set too large for 64 bits ranks the combinations whose index fits, and no others: C(70, 35)
/// exceeds 2^64, so the first 35-subsets of 70 contacts have small indices (0, 1, 2:
/// lexicographic, the last element moving first) and the last one's index does not fit; the
/// same for H3 and a pattern set, whose ranks are products (checked, not wrapping).
#[test]
fn ranks_beyond_64_bits_are_none() {
    let set = CombinationSet::h2(70, 35);
    assert_eq!(set.count(), COUNT_OVERFLOW);
    let subset = |ones: &[usize]| -> Vec<u8> { (0..70).map(|i| if ones.contains(&i) { 1 } else { 3 }).collect() };
    let first: Vec<usize> = (0..35).collect();
    assert_eq!(set.rank(&subset(&first)), Some(0));
    let mut second = first.clone();
    second[34] = 35;
    assert_eq!(set.rank(&subset(&second)), Some(1));
    second[34] = 36;
    assert_eq!(set.rank(&subset(&second)), Some(2));
    let last: Vec<usize> = (35..70).collect();
    assert_eq!(set.rank(&subset(&last)), None);
    // H3 of 70 contacts, 2 in state 1: the subset's rank times 2^68 plus the rest's bits
    let h3 = CombinationSet::h3(70, 2);
    assert_eq!(h3.count(), COUNT_OVERFLOW);
    let mut states = vec![2u8; 70];
    states[0] = 1;
    states[1] = 1;
    assert_eq!(h3.rank(&states), Some(0));
    states[69] = 3;
    assert_eq!(h3.rank(&states), Some(1));
    states[1] = 2;
    states[2] = 1;
    assert_eq!(h3.rank(&states), None, "rank C(69, 1)·2^68 + 1 does not fit in 64 bits");
    // a pattern of 70 contacts (20 in state 1, 20 in state 2, the rest detached)
    let pat = CombinationSet::patterns(70, &[Pattern::rest(20, 20)]);
    assert_eq!(pat.count(), COUNT_OVERFLOW);
    let by_state = |ones: std::ops::Range<usize>, twos: std::ops::Range<usize>| -> Vec<u8> {
        (0..70)
            .map(|i| {
                if ones.contains(&i) {
                    1
                } else if twos.contains(&i) {
                    2
                } else {
                    3
                }
            })
            .collect()
    };
    assert_eq!(pat.rank(&by_state(0..20, 20..40)), Some(0));
    assert_eq!(pat.rank(&by_state(50..70, 30..50)), None);
}
