"""The README's examples run and print what the README says (doctest)."""

import doctest
import pathlib

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def test_readme_examples():
    text = README.read_text(encoding="utf-8")
    blocks = []
    inside = False
    for line in text.splitlines():
        if line.startswith("```python"):
            inside = True
            continue
        if line.startswith("```") and inside:
            inside = False
            continue
        if inside:
            blocks.append(line)
    source = "\n".join(blocks)
    assert ">>>" in source, "README has no python examples"
    parser = doctest.DocTestParser()
    test = parser.get_doctest(source, {}, "README.md", str(README), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.failures == 0, f"{runner.failures} README example(s) failed"
    assert runner.tries >= 5
