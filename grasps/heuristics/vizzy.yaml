# A pgr heuristic learned by `pgr learn` (docs/guides/learn.md). Use it with
#   pgr evaluate GRASPS.parquet -H heuristics/vizzy.yaml
# patterns: enumerated in this order (most frequent in training first); each is every
#   combination with `state1` contacts in state 1 (inside the friction cone), `state2` in
#   state 2 (along the normal) and the rest detached (state 3), for any number of contacts
#   nc >= state1 + state2 (`state3: N` instead of `rest: detached` fits nc = state1 + state2 + N
#   only). `frequency`: the fraction of the training optima with that pattern.
# coverage: the target and the fraction of the training optima the patterns cover (budget: the
#   fraction of BF's combinations the learner was allowed, when given).
# cross_validation: k folds by grasp (seeded); per held-out fold and weighted mean: % of optima
#   covered, % of grasps whose PGR equals BF's (1e-9 relative), mean % error against BF and the
#   combinations as % of BF's (equal and error need bf rows with pattern_pgr, else null).
# training: where the patterns come from (results file and its sha256, frame, objective,
#   friction and force bounds, kg, grasps learned from and grasps left out: with PGR 0, and
#   with a PGR below the feasibility floor, skipped_infeasible, when there are any).
pgr_heuristic: 1
patterns:
- {state1: 2, state2: 2, rest: detached, frequency: 0.370968}
- {state1: 3, state2: 0, rest: detached, frequency: 0.354839}
- {state1: 2, state2: 3, rest: detached, frequency: 0.169355}
- {state1: 3, state2: 1, rest: detached, frequency: 0.056452}
coverage: {target: 0.9, reached: 0.951613}
cross_validation:
  folds: 5
  seed: 0
  by: grasp
  held_out:
  - {grasps: 25, covered_pct: 92.0, equal_pct: 92.0, mean_error_pct: 1.0447, combination_pct: 29.785}
  - {grasps: 25, covered_pct: 96.0, equal_pct: 96.0, mean_error_pct: 0.2163, combination_pct: 29.4005}
  - {grasps: 25, covered_pct: 84.0, equal_pct: 84.0, mean_error_pct: 2.8254, combination_pct: 20.8701}
  - {grasps: 25, covered_pct: 92.0, equal_pct: 92.0, mean_error_pct: 1.3368, combination_pct: 25.4665}
  - {grasps: 24, covered_pct: 95.8333, equal_pct: 95.8333, mean_error_pct: 1.087, combination_pct: 29.2356}
  mean: {grasps: 124, covered_pct: 91.9355, equal_pct: 91.9355, mean_error_pct: 1.3038, combination_pct: 26.9331}
training:
  file: train.parquet
  sha256: 4f593c831cfaf7b5c0e1742846851282591c938086242843b9abd8dd2e4687c4
  compat: none
  objective: syngrasp
  mu: [0.8]
  fmin: [1.0]
  fmax: [30.0]
  kg: [3]
  contacts: [3, 4, 5, 6, 7, 8]
  grasps: 124
  skipped_pgr0: 0
  skipped_infeasible: 8
pgr_version: 0.1.0
date: '2026-12-25T06:09:32+00:00'
