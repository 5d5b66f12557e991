import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_is_clean():
    """ruff (installed by the [test] extra) finds nothing."""
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "rawsafe", "proofs", "tests", "property_tests",
                          "examples"], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
