"""Property campaigns: hypothesis strategies for random worlds, three named properties, ``rawsafe fuzz``.

Needs the ``campaigns`` extra (hypothesis): ``pip install "rawsafe[campaigns]"``.
"""
