import yaml

import torchrl_grmpn as tg
from torchrl_grmpn.cli.generate import main
from torchrl_grmpn.data.presets import PRESET_FIELDS, preset_dir


def test_cli_generates_a_maze_dataset(tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["maze", "--size", "8", "--num", "5", "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    ds = tg.data.load(out)
    assert len(ds) == 5 and ds.manifest["params"] == {"size": 8}


def test_cli_split_params_and_errors(tmp_path):
    out = tmp_path / "i"
    rc = main(["irregular", "--num-nodes", "10", "--kind", "sparse", "--splits", "train=4,test=2",
               "--split-param", "test.num_nodes=20", "--out", str(out), "--no-progress"])
    assert rc == 0
    assert tg.data.load(out).split("test").info["num_nodes"] == 20
    assert main(["maze", "--num", "3"]) == 2  # no --out
    assert main(["--preset", "nope"]) == 2


def test_presets_cover_the_paper_tables():
    names = set(tg.data.list_presets())
    for size in (12, 16, 20):
        for n in (200, 1000, 5000):
            assert f"maze{size}_{n}" in names
    assert {"dense10", "dense100", "sparse10", "sparse100", "treelike50"} <= names
    for name in names:
        data = yaml.safe_load((preset_dir() / f"{name}.yaml").read_text())
        assert tuple(sorted(data)) == tuple(sorted(PRESET_FIELDS)) and data["name"] == name
    p = tg.data.load_preset("dense10")
    assert p["split_params"]["test150"]["num_nodes"] == 150 and p["params"]["num_nodes"] == 10
    assert sum(tg.data.load_preset("sparse100")["splits"].values()) == 10000


def test_cli_preset(tmp_path, monkeypatch):
    import torchrl_grmpn.data.presets as presets

    real = presets.load_preset

    def small(name):
        p = real(name)
        p["splits"] = {k: 2 for k in p["splits"]}
        return p

    monkeypatch.setattr(presets, "load_preset", small)
    assert main(["--preset", "treelike50", "--out", str(tmp_path / "t"), "--no-progress"]) == 0
    ds = tg.data.load(tmp_path / "t")
    assert ds.split("test").info["num_nodes"] == 150 and len(ds) == 2
