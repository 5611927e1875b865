"""The type stub of usrt._core, generated from the built module by pybind11-stubgen.

    python scripts/core_stub.py --write   # regenerate python/usrt/_core.pyi
    python scripts/core_stub.py --check   # exit 1, with the diff, if the committed stub differs
"""

import argparse
import difflib
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STUB = os.path.join(ROOT, "python", "usrt", "_core.pyi")


def generate():
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([sys.executable, "-m", "pybind11_stubgen", "usrt._core", "--output-dir", out, "--exit-code"],
                       check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(out, "usrt", "_core.pyi")) as f:
            return f.read()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="write python/usrt/_core.pyi")
    mode.add_argument("--check", action="store_true", help="fail if python/usrt/_core.pyi is not the generated stub")
    args = ap.parse_args()
    stub = generate()
    if args.write:
        with open(STUB, "w") as f:
            f.write(stub)
        return 0
    with open(STUB) as f:
        committed = f.read()
    if committed == stub:
        return 0
    sys.stdout.writelines(difflib.unified_diff(committed.splitlines(True), stub.splitlines(True),
                                               "python/usrt/_core.pyi (committed)", "generated from usrt._core"))
    print("python/usrt/_core.pyi is stale: run `make stub` and commit it", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
