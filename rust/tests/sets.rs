//! The combination sets of SPEC §5: counts, rules, seeking, the reference order.

use pgr::states::{binomial, states_string, CombinationSet, COUNT_OVERFLOW};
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
    let uniq: HashSet<_> = v.iter().collect();
    assert_eq!(uniq.len(), v.len(), "duplicates");
    for (i, s) in v.iter().enumerate() {
        assert!(rule(s), "{} breaks the rule", s);
        // seeking gives the same combination as stepping
        assert_eq!(&states_string(set.cursor(i as u64).states()), s);
    }
}

fn n_of(s: &str, d: char) -> usize {
    s.chars().filter(|&c| c == d).count()
}

#[test]
fn counts_and_rules_for_1_to_9_contacts() {
    for nc in 1..=9usize {
        check(&CombinationSet::bf(nc), 3u64.pow(nc as u32), |_| true);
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
}

#[test]
fn counts_up_to_13_contacts() {
    assert_eq!(CombinationSet::bf(13).count(), 1_594_323);
    assert_eq!(CombinationSet::h3(13, 3).count(), 286 * 1024);
    assert_eq!(CombinationSet::h4(13).count(), 78 * (55 + 165));
    assert_eq!(CombinationSet::bf(41).count(), COUNT_OVERFLOW);
}
