# pre-commit install  (pip install ".[lint]"); the same checks as scripts/lint.sh, on the
# changed files where the tool allows it. The configuration of each tool is in pyproject.toml
# ([tool.ruff], [tool.mypy]) and Cargo.toml ([lints]). Local hooks only: nothing is fetched
# from a hook repository (the machines reach the package registries only).
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: python -m ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format --check
        entry: python -m ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: rustfmt
        name: cargo fmt --check
        entry: cargo fmt --all -- --check
        language: system
        types: [rust]
        pass_filenames: false
      - id: clippy
        name: cargo clippy -D warnings
        entry: cargo clippy --quiet --all-targets --features python -- -D warnings
        language: system
        types: [rust]
        pass_filenames: false
      - id: mypy
        name: mypy python/tdcr
        entry: python -m mypy python/tdcr
        language: system
        types_or: [python, pyi]
        files: ^python/
        pass_filenames: false
