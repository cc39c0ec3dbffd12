"""README.md: its Python example runs, and its results table is the one `grmpn reproduce --collect` writes."""
import pathlib
import re
import shutil

from torchrl_grmpn.report.paper.summary import SUMMARY_MARKER, read_summary_block, summary_block

ROOT = pathlib.Path(__file__).resolve().parents[2]
README, RESULTS = ROOT / "README.md", ROOT / "docs" / "results.md"


def test_readme_opens_with_the_two_setup_commands():
    text = README.read_text()
    first = re.search(r"```bash\n(.*?)```", text, re.S).group(1)
    assert [line.split("#")[0].strip() for line in first.strip().splitlines()] == ["make demo", "make test"]


def _run_readme_block(heading: str, capsys) -> str:
    """Run the README's Python block under ``## heading`` (at most 10 lines); its printed output."""
    code = re.search(rf"## {heading}\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    assert len(code.strip().splitlines()) <= 10
    exec(compile(code, "README.md", "exec"), {})
    return capsys.readouterr().out


def test_readme_python_example_runs(capsys):
    out = _run_readme_block("Plan on your own graph", capsys)
    assert "'optimal_path'" in out and "'acc'" in out


def test_readme_arm_example_runs(capsys):
    out = _run_readme_block("Plan an arm motion", capsys)
    assert "Dijkstra" in out and "OMPL" in out and "reached" in out


def test_readme_terrain_example_runs(capsys):
    out = _run_readme_block("Learn a cost from demonstrations", capsys)
    assert "learned" in out and "naive" in out and "fastest" in out and "goal not reached" not in out


def test_summary_blocks_are_generated_from_the_results_tables():
    results = RESULTS.read_text()
    for path in (README, RESULTS):
        assert path.read_text().count(SUMMARY_MARKER) == 2, path
        assert read_summary_block(path) == summary_block(path, results), f"{path}: run grmpn reproduce --collect"


def test_collect_writes_the_readme_table(tmp_path):
    """`grmpn reproduce table7 --collect` on a copy of the repository's files leaves the README's table as it is."""
    from torchrl_grmpn.cli.reproduce import main

    (tmp_path / "docs").mkdir()
    shutil.copy(RESULTS, tmp_path / "docs" / "results.md")
    readme = tmp_path / "README.md"
    readme.write_text(README.read_text().replace(read_summary_block(README), "stale"))
    assert main(["table7", "--collect", "--root", str(tmp_path / "runs"), "--results",
                 str(tmp_path / "docs" / "results.md")]) == 0
    assert read_summary_block(readme) == read_summary_block(README)
    assert read_summary_block(tmp_path / "docs" / "results.md") == read_summary_block(RESULTS)
