# The paper's human-hand study (docs/method.md §11): SynGrasp's paradigmatic hand at its mean posture
# (synergies 0), hard-finger contacts at fraction alpha of links (finger.link), the object
# centre at the mean of the contacts, every normal pointing from its contact to that centre.
#   pgr grasp grasps/human_study.yaml -o human.parquet
#   pgr evaluate human.parquet -H bf -H h2 -H h3 -H h4 --compat syngrasp -o human_res.parquet
#   pgr compare human_res.parquet --baseline bf
hand: hands/human.yaml
motors: [0, 0, 0]
contact_grasps:   # contacts: [finger, link, alpha]
  - id: human-03
    contacts: [[1, 4, 0.5], [2, 4, 0.5], [3, 4, 0.5]]
  - id: human-04
    contacts: [[1, 4, 0.5], [2, 4, 0.5], [3, 4, 0.5], [4, 4, 0.5]]
  - id: human-05
    contacts: [[1, 4, 0.5], [2, 4, 0.5], [3, 4, 0.5], [4, 4, 0.5], [5, 4, 0.5]]
  - id: human-06
    contacts: [[1, 3, 0.5], [2, 3, 0.5], [3, 3, 0.5], [1, 4, 0.5], [2, 4, 0.5], [3, 4, 0.5]]
  - id: human-08
    contacts: [[1, 2, 0.0], [2, 2, 0.0], [3, 2, 0.0], [4, 2, 0.0],
               [1, 4, 0.7], [2, 4, 0.7], [3, 4, 0.7], [4, 4, 0.7]]
  - id: human-09
    contacts: [[1, 2, 0.5], [2, 2, 0.5], [3, 2, 0.5], [1, 3, 0.5], [2, 3, 0.5], [3, 3, 0.5],
               [1, 4, 0.5], [2, 4, 0.5], [3, 4, 0.5]]
  - id: human-10
    contacts: [[1, 2, 0.0], [2, 2, 0.0], [3, 2, 0.0], [4, 2, 0.0], [5, 2, 0.0],
               [1, 4, 0.7], [2, 4, 0.7], [3, 4, 0.7], [4, 4, 0.7], [5, 4, 0.7]]
  - id: human-12
    contacts: [[1, 2, 0.5], [2, 2, 0.5], [3, 2, 0.5], [4, 2, 0.5], [1, 3, 0.5], [2, 3, 0.5],
               [3, 3, 0.5], [4, 3, 0.5], [1, 4, 0.5], [2, 4, 0.5], [3, 4, 0.5], [4, 4, 0.5]]
