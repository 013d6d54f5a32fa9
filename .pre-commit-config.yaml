# Formatting and lint before each commit: `pip install -e ".[dev]" && pre-commit install`.
# The same checks run in scripts/test.sh; these hooks use the tools of the active
# environment and the Rust toolchain (language: system), so versions never drift apart.
repos:
  - repo: local
    hooks:
      - id: cargo-fmt
        name: cargo fmt
        entry: cargo fmt --all --
        language: system
        types: [rust]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types_or: [python, pyi]
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types_or: [python, pyi]
