"""`grmpn`'s help and errors: a usage with an example for every command; one line and exit status 2 per error."""
import subprocess
import sys

import networkx as nx
import pytest

from torchrl_grmpn.cli import COMMANDS, main


def _run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as e:  # argparse's --help
        rc = e.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_top_level_help_lists_every_command_with_an_example(capsys):
    rc, out, _ = _run(capsys, "--help")
    assert rc == 0 and out.startswith("usage: grmpn")
    assert "``" not in out and "=====" not in out  # a usage text, not reStructuredText
    for name, (_, summary, example) in COMMANDS.items():
        assert f"  {name}" in out and summary in out and example in out


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_command_help_has_a_usage_and_an_example(capsys, command):
    rc, out, _ = _run(capsys, command, "--help")
    assert rc == 0 and out.startswith(f"usage: grmpn {command}")
    assert f"\n  grmpn {command} " in out.split("examples:", 1)[1]
    assert "``" not in out


def test_unknown_command_is_a_usage_error(capsys):
    rc, _, err = _run(capsys, "frobnicate")
    assert rc == 2 and "invalid choice: 'frobnicate'" in err


@pytest.fixture
def graph_file(tmp_path):
    G = nx.Graph()
    G.add_weighted_edges_from([(0, 1, 1.0), (1, 2, 1.0), (3, 4, 1.0)])  # two components
    for n in G:  # coordinates, which read_graph_file turns into "pos"
        G.nodes[n]["x"], G.nodes[n]["y"] = float(n), 0.0
    path = tmp_path / "g.graphml"
    nx.write_graphml(G, path)
    return path


def _one_line_error(rc, err, *needles):
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("grmpn "), err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def test_plan_goal_unreachable_from_start(capsys, graph_file):
    rc, out, err = _run(capsys, "plan", "--checkpoint", "grmpn-gat-irregular-dense", "--graph", str(graph_file),
                        "--start", "3", "--goal", "0")
    _one_line_error(rc, err, "no path from 3 to 0")
    assert "dijkstra" not in out and "planner" not in out  # no wandering walk, no "cost inf"


def test_plan_start_or_goal_not_a_node(capsys, graph_file):
    for arg, value in (("--start", "99"), ("--goal", "77")):
        argv = {"--start": "0", "--goal": "2", arg: value}
        rc, _, err = _run(capsys, "plan", "--checkpoint", "grmpn-gat-irregular-dense", "--graph", str(graph_file),
                          "--start", argv["--start"], "--goal", argv["--goal"])
        _one_line_error(rc, err, f"{arg} {value}", "not a node")


def test_plan_reachable_goal_prints_both_paths(capsys, graph_file):
    rc, out, _ = _run(capsys, "plan", "--checkpoint", "grmpn-gat-irregular-dense", "--graph", str(graph_file),
                      "--start", "0", "--goal", "2")
    assert rc in (0, 1) and "dijkstra: 0 -> 1 -> 2  cost 2.0000" in out


def test_unreadable_graph_file(capsys, tmp_path):
    missing = tmp_path / "missing.graphml"
    rc, _, err = _run(capsys, "plan", "--checkpoint", "grmpn-gat-irregular-dense", "--graph", str(missing),
                      "--start", "0", "--goal", "1")
    _one_line_error(rc, err, "--graph", "missing.graphml")
    broken = tmp_path / "broken.graphml"
    broken.write_text("<graphml><graph><node id='0'></graph>")
    rc, _, err = _run(capsys, "plan", "--checkpoint", "grmpn-gat-irregular-dense", "--graph", str(broken),
                      "--start", "0", "--goal", "1")
    _one_line_error(rc, err, "--graph", "cannot read it")


def test_unknown_or_truncated_checkpoint(capsys, graph_file, tmp_path):
    rc, _, err = _run(capsys, "plan", "--checkpoint", "no-such-model", "--graph", str(graph_file),
                      "--start", "0", "--goal", "2")
    _one_line_error(rc, err, "--checkpoint 'no-such-model'", "grmpn-gat-maze16")  # names the shipped ones
    from torchrl_grmpn.pretrained import PRETRAINED_DIR

    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes((PRETRAINED_DIR / "grmpn-gat-maze16.pt").read_bytes()[:300])
    for command in (["plan", "--graph", str(graph_file), "--start", "0", "--goal", "2"],
                    ["eval", "--data", str(tmp_path)]):
        rc, _, err = _run(capsys, command[0], "--checkpoint", str(truncated), *command[1:])
        _one_line_error(rc, err, "truncated.pt")


def test_eval_unreadable_dataset(capsys, tmp_path):
    rc, _, err = _run(capsys, "eval", "--checkpoint", "grmpn-gat-maze16", "--data", str(tmp_path / "nothing"))
    _one_line_error(rc, err, "--data", "nothing")


def test_debug_shows_the_traceback(capsys, graph_file):
    with pytest.raises(ValueError, match="no path from 3 to 0"):
        main(["--debug", "plan", "--checkpoint", "grmpn-gat-irregular-dense", "--graph", str(graph_file),
              "--start", "3", "--goal", "0"])


def test_the_installed_entry_point_prints_one_line(graph_file):
    """The real process: no traceback on stderr, exit status 2."""
    r = subprocess.run([sys.executable, "-m", "torchrl_grmpn.cli", "plan", "--checkpoint", "grmpn-gat-irregular-dense",
                        "--graph", str(graph_file), "--start", "4", "--goal", "1"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 2 and r.stderr.strip() == (
        "grmpn plan: error: no path from 4 to 1 (--goal cannot be reached from --start)"), r.stderr
