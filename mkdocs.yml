site_name: pgr — Potential Grasp Robustness
site_description: Potential Grasp Robustness of robot grasps, brute force and heuristics, with a Rust core
docs_dir: docs
exclude_docs: |
  gen_reference.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Guides:
      - guides/quickstart.md
      - guides/paper.md
      - guides/posegrid.md
      - guides/learn.md
      - guides/hands.md
      - guides/noise.md
      - guides/cluster.md
  - The method: method.md
  - Reference:
      - reference/cli.md
      - reference/files.md
      - reference/yaml.md
      - reference/exit-codes.md
      - reference/python-api.md
  - Results:
      - results.md
      - performance.md
  - Development:
      - development/index.md
      - development/architecture.md
      - mutation-testing.md
