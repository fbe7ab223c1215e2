# The documentation site: `mkdocs serve` to read it, `mkdocs build --strict` to check it
# (scripts/test does, into a temporary folder). The pages are the Markdown files of docs/.
site_name: Quixote Study
site_description: Agents that learn from stories, and the human-evaluation study that tests them
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - attr_list
  - pymdownx.highlight
  - pymdownx.superfences

# Every warning fails a strict build: a page left out of the nav, a link to a page or an
# anchor that does not exist.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Overview: index.md
  - Pharmacy World: pharmacy-world.md
  - Worlds as data: worlds.md
  - Stories, the tree, and the agents: stories-and-agents.md
  - Replays: replays.md
  - Run a study: run-a-study.md
  - People play the errand: play.md
  - The workbench: workbench.md
  - Analysis: analysis.md
  - Robustness: robustness.md
  - Deploy: deploy.md
  - Measurements: measurements.md
  - Same seed, same agent, on every machine: reproducibility.md
