# The style and type checks of CI (.ci/run) before each commit: `pip install pre-commit && pre-commit install`.
# Local hooks: the tools are the ones of the project's environment (pip install ".[test]", rustup).
repos:
  - repo: local
    hooks:
      - id: cargo-fmt
        name: cargo fmt --check
        entry: cargo fmt --check
        language: system
        types: [rust]
        pass_filenames: false
      - id: ruff-check
        name: ruff check
        entry: ruff check python tests benchmarks docs
        language: system
        types: [python]
        pass_filenames: false
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check python tests benchmarks docs
        language: system
        types: [python]
        pass_filenames: false
      - id: mypy
        name: mypy
        entry: mypy
        language: system
        types: [python]
        pass_filenames: false
      - id: cargo-clippy
        name: cargo clippy
        entry: cargo clippy --release --features python,fault-injection --all-targets -- -D warnings
        language: system
        types: [rust]
        pass_filenames: false
