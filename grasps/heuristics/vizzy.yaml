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
#   friction and force bounds, kg, grasps learned from and grasps left out with PGR 0).
pgr_heuristic: 1
patterns:
- {state1: 3, state2: 0, rest: detached, frequency: 0.393939}
- {state1: 2, state2: 2, rest: detached, frequency: 0.348485}
- {state1: 2, state2: 3, rest: detached, frequency: 0.159091}
coverage: {target: 0.9, reached: 0.901515}
cross_validation:
  folds: 5
  seed: 0
  by: grasp
  held_out:
  - {grasps: 27, covered_pct: 77.7778, equal_pct: 77.7778, mean_error_pct: 3.5512, combination_pct: 21.4889}
  - {grasps: 27, covered_pct: 100.0, equal_pct: 100.0, mean_error_pct: 0.0, combination_pct: 29.4138}
  - {grasps: 26, covered_pct: 88.4615, equal_pct: 88.4615, mean_error_pct: 1.9726, combination_pct: 21.4722}
  - {grasps: 26, covered_pct: 92.3077, equal_pct: 92.3077, mean_error_pct: 0.4818, combination_pct: 26.2592}
  - {grasps: 26, covered_pct: 100.0, equal_pct: 100.0, mean_error_pct: 0.0, combination_pct: 28.8422}
  mean: {grasps: 132, covered_pct: 91.6667, equal_pct: 91.6667, mean_error_pct: 1.2098, combination_pct: 25.4946}
training:
  file: train.parquet
  sha256: ec627a73f6195553eed40d488ca7fa2200ec70ecf673ea1083df6873c57b87ee
  compat: none
  objective: syngrasp
  mu: [0.8]
  fmin: [1.0]
  fmax: [30.0]
  kg: [3]
  contacts: [3, 4, 5, 6, 7, 8]
  grasps: 132
  skipped_pgr0: 0
pgr_version: 0.1.0
date: '2026-12-22T14:26:29+00:00'
