site_name: pdmission
site_description: Plan partial-discharge inspection missions for manipulators on high-voltage switchgear
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.superfences
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
exclude_docs: |
  figures.py
nav:
  - Home: index.md
  - Mission files: mission-files.md
  - Arms from URDF: urdf-arms.md
  - Solvers: solvers.md
  - Learned solvers: learned.md
  - Energy models: energy-models.md
  - "Safety: geometry, motion planning, stations": safety.md
  - Line-ups and Dask: lineups.md
  - Comparisons: compare.md
  - Performance: performance.md
  - Writing plugins: plugins.md
  - Command line: cli.md
  - Robustness: robustness.md
  - Python API: python-api.md
  - The 3-D viewer and the export: viewer-and-export.md
  - The MuJoCo replay: replay.md
  - How the paper is read: paper-reading.md
  - Report changes: changes.md
