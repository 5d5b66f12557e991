import rawsafe


def test_all_matches_exports_and_has_docstrings():
    assert sorted(rawsafe.__all__) == sorted(set(rawsafe.__all__))
    for name in rawsafe.__all__:
        obj = getattr(rawsafe, name)
        assert obj.__doc__ and obj.__doc__.strip(), name
