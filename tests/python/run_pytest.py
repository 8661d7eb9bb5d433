#!/usr/bin/python3
"""Runs the Python SDK's pytest suite for CTest (tests/python/CMakeLists.txt).
  run_pytest.py TEST_DIR [pytest arguments, e.g. --vte_server BIN ...]
Exit 77 (CTest's skip code) when pytest is not installed; pytest's own exit
code otherwise, except that collecting no test at all (pytest's 5) fails
with 1: a suite that ran nothing has not passed."""
import importlib.util
import sys


def main():
    if importlib.util.find_spec("pytest") is None:
        print("SKIP: pytest is not installed for %s (Debian package python3-pytest, "
              "see scripts/install-deps.sh)" % sys.executable)
        return 77
    import pytest

    test_dir, rest = sys.argv[1], sys.argv[2:]
    # no cache or bytecode written into the source tree
    rc = pytest.main([test_dir, "--rootdir", test_dir, "-p", "no:cacheprovider", "-v"] + rest)
    if rc == pytest.ExitCode.NO_TESTS_COLLECTED:
        print("FAIL: pytest collected no test in %s" % test_dir)
        return 1
    return int(rc)


if __name__ == "__main__":
    sys.exit(main())
