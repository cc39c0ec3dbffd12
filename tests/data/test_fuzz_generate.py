"""Property-based fuzzing of ``tg.data.generate``'s parameters.

Either the call writes a dataset that loads (manifest verified, every split a valid graph batch with
the requested counts), or it raises ``ValueError``/``TypeError`` naming the parameter at fault, and
leaves nothing behind.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

import torchrl_grmpn as tg
from tests.fuzzing import assert_names, fuzz_settings, runs

ANY = st.one_of(st.none(), st.booleans(), st.integers(-3, 12), st.floats(-2, 12), st.just(float("nan")),
                st.text(max_size=3), st.lists(st.integers(-1, 9), max_size=3))

#: generator -> {parameter: values a user might pass (valid ones included)}
PARAMS = {
    "maze": {
        "size": st.one_of(st.integers(4, 7), ANY),
        "cost": st.one_of(st.sampled_from(["gppn", "vin"]), ANY),
        "num_demos": st.one_of(st.integers(0, 3), ANY),
        "decimation": st.one_of(st.floats(0, 1), ANY),
        "sizes": ANY,  # not a parameter of the generator
    },
    "irregular": {
        "num_nodes": st.one_of(st.integers(4, 12), ANY),
        "kind": st.one_of(st.sampled_from(["dense", "sparse", "tree"]), ANY),
        "theta": st.one_of(st.floats(1, 100), ANY),
        "num_demos": st.one_of(st.integers(0, 2), ANY),
    },
}
WRITER = {
    "num": st.one_of(st.integers(1, 3), ANY),
    "seed": st.one_of(st.integers(0, 5), ANY),
    "workers": st.one_of(st.just(1), ANY),
    "chunk_size": st.one_of(st.integers(1, 3), ANY),
}


@st.composite
def calls(draw):
    generator = draw(st.sampled_from(sorted(PARAMS)))
    defaults = {"maze": {"size": 5}, "irregular": {"num_nodes": 6}}[generator]
    params, writer, changed = dict(defaults), {"num": 2}, []
    for name in draw(st.lists(st.sampled_from(sorted(PARAMS[generator])), max_size=2, unique=True)):
        params[name] = draw(PARAMS[generator][name])
        changed.append(name)
    for name in draw(st.lists(st.sampled_from(sorted(WRITER)), max_size=1, unique=True)):
        writer[name] = draw(WRITER[name])
        changed.append(name)
    return generator, params, writer, changed


@pytest.mark.parametrize("examples", runs(150, slow=10_000))
def test_generate_writes_a_valid_dataset_or_names_the_parameter(examples):
    @fuzz_settings(examples)
    @given(calls())
    def prop(call):
        generator, params, writer, changed = call
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "ds"
            try:
                tg.data.generate(generator, out, progress=False, **writer, **params)
            except (ValueError, TypeError) as err:
                assert changed, f"the default call failed: {err}"
                assert_names(err, *changed, *(["splits"] if "num" in changed else []))
                assert sorted(p.name for p in Path(d).iterdir() if not p.name.endswith(".lock")) == []
                return
            ds = tg.data.load(out)  # the manifest and every sha256 verified
            split = ds.split("train")
            assert len(split) == writer["num"]
            gb = split[0 : len(split)]
            tg.graphs.check_graph_batch(gb)
            assert [p.name for p in Path(d).iterdir() if p.name.startswith(".ds.tmp")] == []

    prop()
