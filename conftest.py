# Keep `python -m rawsafe` from running when pytest imports modules for doctests.
collect_ignore = ["rawsafe/__main__.py"]
