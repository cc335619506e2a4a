# The documentation site: `make docs` (a strict build: a broken link or a page left out
# of the navigation fails it), then open site/index.html.  Pages under docs/reference/
# cli.md, scenarios.md and docs/results/tables.md are generated (tools/docs/pages.py).
site_name: qbo-prolog
site_description: Q.bo reaches a visual target, driven by a SWI-Prolog decision program over TCP
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
extra_css:
  - stylesheets/extra.css
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - qbo-prolog: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - Write your own decision program: tutorials/own-program.md
      - Run a mission: tutorials/missions.md
      - Evaluate programs: tutorials/evaluate.md
      - Evaluate on a Dask cluster: tutorials/cluster.md
      - Look at a run in Foxglove: tutorials/foxglove.md
      - Drive the worlds from Gymnasium: tutorials/gymnasium.md
      - The simulated Q.bo over ROS: tutorials/ros.md
      - Drive a real Q.bo: tutorials/real-qbo.md
  - Concepts:
      - The behaviour: concepts/behaviour.md
      - The decision programs: concepts/decision-programs.md
      - The protocol: concepts/protocol.md
      - The body: concepts/body.md
      - The eye: concepts/eye.md
  - Reference:
      - "The `qbo` command line": reference/cli.md
      - Scenarios: reference/scenarios.md
      - "The protocol: the specification": reference/protocol.md
      - The Q.bo's facts: reference/qbo-facts.md
      - The Prolog API: reference/prolog.md
      - Layout: reference/layout.md
      - Tests: reference/tests.md
  - Results:
      - Results at a glance: results/overview.md
      - Evaluation tables: results/tables.md
      - Evaluation results: results/evaluation.md
      - Mission results: results/missions.md
      - Results over ROS: results/ros.md
      - Benchmark results: results/bench.md
  - Benchmarks: benchmarks.md
