//! Pose variation (SPEC §9): palm lift, the headline cell, the per-side count.

mod common;

use common::{vizzy, vizzy_closing};
use pgr::control::Control;
use pgr::objects::Shape;
use pgr::posevar::{palm_lift, Method, Study, Variation};
use pgr::quasistatic::StateTwoFrame;
use pgr::settings::Settings;
use pgr::states::Heuristic;

fn study() -> Study {
    Study {
        hand: vizzy(),
        shape: Shape::Cube { dims: [60.0; 3] },
        rpy: [0.0; 3],
        closing: vizzy_closing(),
        settings: Settings { frame: StateTwoFrame::SyngraspZ, ..Settings::default() },
        heuristic: Heuristic::Bf,
        patterns: Vec::new(),
        mu: 0.8,
        fmin: 1.0,
        fmax: 30.0,
        variation: Variation::default(),
        max_combinations: 20_000_000,
        weight: Default::default(),
        noise: None,
    }
}

#[test]
fn palm_lift_keeps_the_lowest_edge() {
    let s = Shape::Cube { dims: [60.0, 40.0, 60.0] };
    assert_eq!(palm_lift(&s, 0, 0.0), 0.0);
    let a: f64 = 0.1;
    // rolled about x: the lowest corner is at -(20 sin a + 30 cos a) below the centre
    assert!((palm_lift(&s, 0, a) - (20.0 * a.sin() + 30.0 * a.cos() - 30.0)).abs() < 1e-12);
    assert!((palm_lift(&s, 1, -a) - (30.0 * a.sin() + 30.0 * a.cos() - 30.0)).abs() < 1e-12);
}

#[test]
fn headline_cell_pgr() {
    // the seed's best PGR cell (83, -5): 49.56
    let st = study();
    let s = st.score([83.0, -5.0, 30.5], [0.0; 3], &Control::default()).unwrap();
    // the paper gives 2 decimals: agreement to its rounding (measured 49.557)
    assert!((s.pgr - 49.56).abs() <= 0.005, "pgr {}", s.pgr);
}

#[test]
fn per_side_counts_each_side() {
    // (83, -5): x one step on each side, y one step on one side: 6 and 3 mm (paper: 6.7 mm)
    let mut st = study();
    st.variation = Variation { method: Method::PerSide, kmax: 5, ..Variation::default() };
    let c = [83.0, -5.0, 30.5];
    let control = Control::default();
    let pgr0 = st.score(c, [0.0; 3], &control).unwrap().pgr;
    assert_eq!(st.axis_variation(c, 0, pgr0, &control).unwrap(), 6.0);
    assert_eq!(st.axis_variation(c, 1, pgr0, &control).unwrap(), 3.0);
    st.variation.method = Method::Symmetric;
    assert_eq!(st.axis_variation(c, 1, pgr0, &control).unwrap(), 0.0);
}

#[test]
fn a_grid_cut_into_parts_gives_the_cells_of_the_whole() {
    // cell k draws its noise from (seed, k): the parts say where they start
    let mut st = study();
    st.heuristic = Heuristic::H4;
    st.variation = Variation { kmax: 2, ..Variation::default() };
    st.noise = Some(pgr::noise::Noise { pos_sigma_mm: [1.0, 1.0, 0.0], rot_sigma: [0.02; 3], samples: 3, seed: 7, psi: 3.0 });
    let centers = [[71.0, -5.0, 30.5], [74.0, -5.0, 30.5], [77.0, -5.0, 30.5]];
    let control = Control::default();
    let key = |c: &pgr::posevar::Cell| (c.score.pgr.to_bits(), c.pos_var, c.rot_var, c.noise.map(|n| (n.mean.to_bits(), n.p_success.to_bits())));
    let whole: Vec<_> = st.grid(&centers, &control).unwrap().iter().map(key).collect();
    let mut parts: Vec<_> = st.grid_from(&centers[..1], 0, &control).unwrap().iter().map(key).collect();
    parts.extend(st.grid_from(&centers[1..], 1, &control).unwrap().iter().map(key));
    assert_eq!(whole, parts);
    // the offset matters: the same cells numbered from 0 draw other noise
    let shifted: Vec<_> = st.grid_from(&centers[1..], 0, &control).unwrap().iter().map(key).collect();
    assert_ne!(whole[1..], shifted[..]);
}

#[test]
fn no_cell_is_scored_after_a_cancel() {
    // `done` counts the cells scored: once the grid is cancelled it grows by at most the cells
    // already past their last check on the two workers, and the grid says it was cancelled
    let mut st = study();
    st.heuristic = Heuristic::H4;
    st.variation = Variation { kmax: 2, ..Variation::default() };
    let centers: Vec<[f64; 3]> = (0..200).map(|i| [60.0 + (i % 20) as f64, -20.0 + (i / 20) as f64, 30.5]).collect();
    let control = Control::per_item();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let at_stop = std::thread::scope(|s| {
        let watcher = s.spawn(|| {
            while control.progress().0 < 3 {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            control.stop();
            control.progress().0
        });
        let grid = pool.install(|| st.grid(&centers, &control));
        assert!(matches!(grid, Err(pgr::posevar::GridError::Cancelled)));
        watcher.join().unwrap()
    });
    let (done, total) = control.progress();
    assert_eq!(total, 200);
    assert!((3..=at_stop + 2).contains(&done), "{} cells scored, {} when cancelled", done, at_stop);
}
