#!/usr/bin/env bash
# Mutation testing of the Python layer (docs/mutation-testing.md; not part of CI): mutmut on
# compare.py, io.py and schema.py with the tests that exercise them.
#
# mutmut names modules from a ./, src/ or source/ root, and the package lives in python/, so
# the run happens in a staging folder (default /tmp/pgr-mutmut) with src/pgr_cli a copy of
# python/pgr_cli (the built _core extension included). Usage, from the repository:
#   PGR_REFERENCE_DATA=../shared/data/syngrasp-vizzy tests/mutmut.sh      # then: cd /tmp/pgr-mutmut && mutmut results
# PGR_MUTMUT_CHILDREN (default 1) sets how many mutants run at once.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
stage="${PGR_MUTMUT_STAGE:-/tmp/pgr-mutmut}"
python="${PYTHON:-python}"
rm -rf "$stage"
mkdir -p "$stage/src" "$stage/mutants/src"
cp -r "$repo/python/pgr_cli" "$stage/src/pgr_cli"
cp -r "$repo/tests" "$repo/grasps" "$repo/README.md" "$stage/"
cat > "$stage/pyproject.toml" <<'TOML'
[tool.mutmut]
source_paths = ["src/pgr_cli/"]
only_mutate = ["src/pgr_cli/compare.py", "src/pgr_cli/io.py", "src/pgr_cli/schema.py"]
also_copy = ["grasps/", "README.md"]
# The two tests that signal a child `pgr` process are left out: under mutmut the child does
# not stop (and mutmut cannot see what a child process runs anyway).
pytest_add_cli_args = ["-p", "no:cacheprovider", "-q", "-k", "not test_subprocess_interrupt and not test_an_interrupted_run_leaves_no_new_folders"]
pytest_add_cli_args_test_selection = [
    "tests/test_compare.py",
    "tests/test_compare_human.py",
    "tests/test_cli_errors.py",
    "tests/test_evaluate.py",
    "tests/test_import.py",
    "tests/test_hostile_paths.py",
    "tests/test_schema.py",
]
TOML
cd "$stage"
# child `pgr` processes of the tests import the mutated copy too
PYTHONPATH="$stage/mutants/src" "$python" -m mutmut run --max-children "${PGR_MUTMUT_CHILDREN:-1}"
