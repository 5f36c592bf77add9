# The documentation site: `mkdocs build --strict` (the test suite builds it, warnings are errors) or
# `mkdocs serve`. The pages are docs/*.md; the API reference is generated from the docstrings.
site_name: quadroar-mj
site_description: The Quadroar low-Reynolds-number swimmer, as an exact resistive model and in MuJoCo
docs_dir: docs
site_dir: site
strict: true
theme:
  name: readthedocs
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Units: units.md
  - Assumptions and limits: assumptions.md
  - Scenario files: scenarios.md
  - Backends: backends.md
  - MuJoCo plugin: plugin.md
  - Walls and contact: walls.md
  - Thermal noise: thermal.md
  - The flow it drives: flow.md
  - The I-frame's drag: frame.md
  - Orbits: orbits.md
  - Stokes flow: stokes.md
  - Strokes: strokes.md
  - Parameter sweeps: sweeps.md
  - Environments: envs.md
  - Extending: extending.md
  - Architecture: architecture.md
  - Testing: testing.md
  - API reference: api.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
