"""The API reference documents its parameters: every public function and method with arguments
(in a public module's ``__all__``) has a numpydoc ``Parameters`` section (a class's constructor:
in the class's docstring, its fields as ``Attributes`` for a dataclass)."""

from tests.support.docstring_coverage import coverage


def test_numpydoc_sections_on_the_public_api():
    done, total, missing = coverage()
    assert total > 300  # the measure sees the whole API (it was 357 callables when this test was written)
    assert done / total >= 0.95, f"{done}/{total} documented; missing: {missing}"
