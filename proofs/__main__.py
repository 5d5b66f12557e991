import sys

from . import format_table, run_all

outcomes = run_all()
print(format_table(outcomes))
sys.exit(0 if all(o.ok for o in outcomes) else 1)
