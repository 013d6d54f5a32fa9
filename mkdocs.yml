# The documentation site: `mkdocs build --strict` (scripts/test.sh builds it with warnings as
# errors, so a broken link, anchor or API reference fails the test command);
# `mkdocs serve` to read it locally at http://127.0.0.1:8000.
site_name: reentry-mc
site_description: Monte Carlo dispersions of the re-entry attitude dynamics of recoverable sounding-rocket payloads, to parachute deployment
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            extensions:
              - docs/_ext/rst_roles.py:RstRoles
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
nav:
  - Home: index.md
  - Getting started:
      - Install: install.md
      - A first run: first_run.md
  - Tasks:
      - The verdict: verification.md
      - Your own payload: own_payload.md
      - The vehicle file: vehicle_file.md
      - Dispersions: dispersions.md
      - The parachute: parachute.md
      - Studies: studies.md
      - Flights: flights.md
      - The 6-DOF model: six_dof.md
      - Running on Dask: distributed.md
      - File formats: file_formats.md
  - Model and validation:
      - The model: model.md
      - The paper vehicle: paper_vehicle.md
      - Reproduction of the paper: reproduction.md
      - Step convergence: convergence.md
      - Validation: validation.md
  - Performance: performance.md
  - API reference: api.md
  - Changelog: changelog.md
