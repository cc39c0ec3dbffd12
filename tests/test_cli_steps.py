"""`grmpn plan` / `grmpn eval` with `--steps auto` and `--anytime`."""
import json

import networkx as nx
import pytest

from torchrl_grmpn.cli import main


def _run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as e:
        rc = e.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_plan_with_auto_steps_runs_at_least_the_hop_count_of_a_long_path(capsys, tmp_path):
    n = 40
    G = nx.path_graph(n)
    for i in G.nodes:
        G.nodes[i]["x"], G.nodes[i]["y"] = i / n, 0.0
    path = tmp_path / "path.graphml"
    nx.write_graphml(G, path)
    rc, out, err = _run(capsys, "--quiet", "plan", "--checkpoint", "grmpn-gat-irregular-treelike", "--graph", str(path),
                        "--start", "0", "--goal", str(n - 1), "--steps", "auto", "--anytime", "--json")
    assert rc in (0, 1), err
    res = json.loads(out)
    assert n - 1 <= res["steps"] <= 4 * (n - 1)


@pytest.mark.parametrize("bad", ["0", "many", "-3"])
def test_bad_steps_is_a_usage_error_naming_it(capsys, bad):
    rc, _, err = _run(capsys, "eval", "--checkpoint", "grmpn-gat-maze16", "--data", "nowhere", "--steps", bad)
    assert rc == 2 and "--steps" in err and "auto" in err
