# The manual and the API reference: `make docs` (= mkdocs build --strict; a broken link, anchor or
# reference fails). No network: the built-in theme, pygments for code, mkdocstrings reading the source.
site_name: edvrp
site_description: Exact and hybrid optimisation for the Entrance-Dependent Vehicle Routing Problem in farms
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/rst_roles.py   # Sphinx roles of the docstrings (:func:`x`) shown as code

theme:
  name: readthedocs
  highlightjs: false          # the theme's highlight.js comes from a CDN; pygments runs at build time
  navigation_depth: 3

extra_css:
  - css/pygments.css

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.highlight:
      use_pygments: true
  - pymdownx.superfences

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  not_found: warn

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: false
            merge_init_into_class: true

nav:
  - Home: index.md
  - Quick start: quick-start.md
  - Install: install.md
  - Python API: python-api.md
  - Command line: cli.md
  - Formats: formats.md
  - Farms and GIS: farms.md
  - Methods:
      - Brute force and the simple plan: methods/brute.md
      - OGA, its variants and rand: methods/oga.md
      - Memetic search: methods/memetic.md
      - Exact MIP (HiGHS): methods/mip.md
      - OR-Tools routing: methods/routing.md
      - Bounds and certificates: methods/bounds.md
  - Recipes:
      - A certified optimality gap: recipes/certified-gap.md
      - Warm-started exact solving: recipes/warm-start.md
      - Re-planning after a breakdown: recipes/replan.md
      - The regression oracle: recipes/oracle.md
      - Tanks, hoppers and refill stops: recipes/capacity.md
      - Turns that machines can drive: recipes/turns.md
      - The plan page and the Gantt chart: recipes/view.md
      - Task data for field terminals (ISOXML): recipes/isoxml.md
  - Reports: reports.md
  - Campaigns: campaigns.md
  - External benchmarks: external.md
  - Architecture: architecture.md
  - API reference:
      - edvrp: reference/edvrp.md
      - instances: reference/instances.md
      - heuristics: reference/heuristics.md
      - models: reference/models.md
