import subprocess
import sys

HEAVY = ("cvxpy", "scipy", "sympy", "matplotlib", "clarabel", "scs")


def test_monitor_imports_only_numpy_and_stdlib():
    code = ("import sys, rawsafe.monitor, rawsafe.certificate; "
            f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"the trusted core imported {out.stdout.strip()}"


def test_monitor_sources_import_no_solver():
    import rawsafe

    trusted = ("monitor.py", "_exact.py", "ellipse.py", "footprint.py", "motion.py", "_validate.py",
               "errors.py", "tolerances.py", "certificate.py")
    from pathlib import Path

    root = Path(rawsafe.__file__).parent
    for name in trusted:
        text = (root / name).read_text()
        for mod in HEAVY:
            assert f"import {mod}" not in text and f"from {mod}" not in text, (name, mod)
