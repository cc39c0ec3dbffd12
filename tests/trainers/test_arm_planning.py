"""Planning a Baxter arm motion: roadmap with start = node 0 and goal = node 1, the learned greedy motion checked
exactly (FCL at the edge resolution), Dijkstra and OMPL beside it, bad input, the CLI and the GIF."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.cli import main
from torchrl_grmpn.domains.baxter import prm
from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
from torchrl_grmpn.domains.baxter.prm import motion_states
from torchrl_grmpn.domains.baxter.scene import random_scene
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.domains.baxter.scene_file import load_scene, save_scene
from torchrl_grmpn.planning import (ArmPlan, format_arm_plan, path_is_collision_free, plan_arm_motion,
                                    random_free_configuration)
from torchrl_grmpn.planning.arm import roadmap

NODES = 100


@pytest.fixture(scope="module", autouse=True)
def _one_thread():
    """One intra-op thread: the torch checker's batches slow down many times on a shared, busy CPU otherwise."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


class Oracle(torch.nn.Module):
    """Logits ``sign * -(c_ij + d_j)`` (``d``: the expert cost-to-go); ``sign=-1`` always takes the worst move."""

    def __init__(self, sign: float = 1.0):
        super().__init__()
        self.sign = sign

    def forward(self, td):
        d = tg.graphs.cost_to_go(td).to(td.get(K.EDGE_COST).dtype)  # [1, N]
        nbr, mask, cost = td.get(K.NBR), td.get(K.NBR_MASK), td.get(K.EDGE_COST)
        logits = -self.sign * (cost + torch.gather(d, 1, nbr.flatten(1)).view_as(nbr))
        td.set(K.LOGITS, logits.masked_fill(~mask, float("-inf")))
        return td


@pytest.fixture(scope="module")
def query():
    scene = random_scene(np.random.default_rng(2))
    rng = np.random.default_rng(1)
    return scene, random_free_configuration(scene, rng), random_free_configuration(scene, rng)


@pytest.fixture(scope="module")
def fcl(query):
    return FCLChecker(query[0])


@pytest.fixture(scope="module")
def oracle_plan(query):
    scene, start, goal = query
    return plan_arm_motion(Oracle(), scene, start, goal, num_nodes=NODES, seed=0, ompl=False)


@pytest.fixture(scope="module")
def colliding(query, fcl):
    """A colliding configuration, and two free ones whose straight motion crosses an obstacle."""
    rng = np.random.default_rng(5)
    q = fcl.arm.sample(4000, rng)
    hit = fcl.check(q)
    bad = q[np.flatnonzero(hit)[0]]
    free = q[~hit]
    mid = fcl.check(0.5 * (free[:-1] + free[1:]))
    i = int(np.flatnonzero(mid)[0])
    return bad, free[i], free[i + 1]


# ------------------------------------------------------------------------------------------------ the plan
def test_start_is_node_0_goal_node_1_and_the_oracle_matches_dijkstra(query, oracle_plan):
    _, start, goal = query
    r = oracle_plan
    assert r.reached and r.collision_free and r.success and r.fallback is None
    assert r.nodes[0] == 0 and r.nodes[-1] == 1 and r.dijkstra_nodes[0] == 0 and r.dijkstra_nodes[-1] == 1
    assert np.array_equal(r.path[0], start) and np.array_equal(r.path[-1], goal)
    assert r.path.shape == (len(r.nodes), 7) and r.path.dtype == np.float64
    assert r.cost == pytest.approx(r.dijkstra_cost, rel=1e-6) and abs(r.excess) < 1e-6
    assert r.cost == pytest.approx(np.linalg.norm(np.diff(r.path, axis=0), axis=1).sum())
    assert r.num_nodes == NODES and r.num_edges > 0 and r.steps is None  # a plain module: no steps
    assert r.ompl_cost is None and r.ompl_time_s is None
    assert min(r.plan_time_s, r.roadmap_time_s, r.dijkstra_time_s, r.check_time_s) >= 0


def test_the_planned_motion_is_fcl_free_at_the_edge_resolution(query, fcl, oracle_plan):
    """Recompute the edge-resolution states independently (every joint step <= 1% of its range) and check them."""
    path, rng_j = oracle_plan.path, fcl.arm.joint_range
    states = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.max(np.abs(b - a) / (0.01 * rng_j)))))
        t = np.arange(1, n + 1)[:, None] / n
        states.append(a + t * (b - a))
        assert np.all(np.abs(np.diff(np.concatenate([a[None], states[-1]]), axis=0)) <= 0.01 * rng_j + 1e-12)
    states = np.concatenate(states)
    assert len(states) == oracle_plan.checked_states
    assert np.allclose(states, motion_states(path, rng_j, 0.01), atol=1e-12)
    assert not fcl.check(states).any()
    assert path_is_collision_free(fcl, path)


def test_motion_states_are_the_states_the_roadmap_validates(fcl):
    """The shared helper gives, bit for bit, the interior states ``_validate_edges`` checks on an edge."""
    seen = []

    class Free:  # records every state and calls all of them free, so every level is checked
        def check(self, q):
            seen.append(q.clone())
            return torch.zeros(len(q), dtype=torch.bool)

    pos = torch.as_tensor(fcl.arm.sample(6, np.random.default_rng(0)))
    pairs = torch.tensor([[0, 1], [2, 3], [4, 5]])
    rng_j = torch.as_tensor(fcl.arm.joint_range)
    assert prm._validate_edges(Free(), pos, pairs, 0.02, rng_j).all()
    got = torch.cat(seen).numpy()
    want = np.concatenate([motion_states(pos[list(p)].numpy(), fcl.arm.joint_range, 0.02)[1:-1]
                           for p in pairs.tolist()])
    key = lambda a: a[np.lexsort(a.T[::-1])]  # noqa: E731 - same states, any order
    assert got.shape == want.shape and np.array_equal(key(got), key(want))


def test_a_path_through_a_colliding_configuration_is_not_collision_free(fcl, colliding):
    bad, a, b = colliding
    assert path_is_collision_free(fcl, np.stack([a, a]))
    assert not path_is_collision_free(fcl, np.stack([a, bad, b]))
    assert not fcl.check(np.stack([a, b])).any()  # free nodes ...
    assert not path_is_collision_free(fcl, np.stack([a, b]))  # ... joined by a colliding motion


def test_a_planned_motion_through_an_obstacle_is_reported(query, colliding, monkeypatch):
    """A roadmap whose only route passes a colliding configuration: the result says the motion collides."""
    scene, start, goal = query
    bad = colliding[0]

    def through_bad(checker, num_nodes, rng, k=None, resolution=0.01, fixed=None):
        pos = np.concatenate([fixed, bad[None]])
        pairs = np.array([[0, 2], [2, 1]])
        edges = np.concatenate([pairs, pairs[:, ::-1]])
        return pos, edges, np.linalg.norm(pos[edges[:, 1]] - pos[edges[:, 0]], axis=1)

    monkeypatch.setattr(roadmap, "batched_prm", through_bad)
    r = plan_arm_motion(Oracle(), scene, start, goal, num_nodes=3, ompl=False)
    assert r.nodes == [0, 2, 1] and r.reached and not r.collision_free and not r.success
    r = plan_arm_motion(Oracle(), scene, start, goal, num_nodes=3, ompl=False, fallback="dijkstra")
    assert r.fallback == "dijkstra" and not r.collision_free  # Dijkstra's route collides as well
    assert r.learned_reached and not r.learned_collision_free
    assert "reached, COLLIDES (FCL); returned Dijkstra's motion instead, which COLLIDES" in format_arm_plan(r)


def test_a_failing_planner_falls_back_to_dijkstra_when_asked(query):
    scene, start, goal = query
    worst = Oracle(sign=-1.0)
    r = plan_arm_motion(worst, scene, start, goal, num_nodes=NODES, seed=0, ompl=False)
    assert not r.reached and not r.success and r.excess == float("inf") and r.fallback is None
    assert r.nodes[0] == 0 and "goal not reached" in format_arm_plan(r)
    r2 = plan_arm_motion(worst, scene, start, goal, num_nodes=NODES, seed=0, ompl=False, fallback="dijkstra")
    assert r2.fallback == "dijkstra" and r2.success and r2.nodes == r2.dijkstra_nodes
    assert not r2.learned_reached and "goal not reached" in format_arm_plan(r2)
    assert r2.cost == pytest.approx(r2.dijkstra_cost)


def test_a_grmpn_planner_runs_with_steps_and_anytime(query):
    scene, start, goal = query
    net = tg.modules.GrMPN(variant="gat", hidden=8, steps=3, pos_dim=7, node_inputs="config", node_encoder="mlp")
    r = plan_arm_motion(net, scene, start, goal, num_nodes=NODES, ompl=False, steps=4, anytime=False,
                        fallback="dijkstra")
    assert r.steps == 4 and r.collision_free and r.success
    r = plan_arm_motion(net, scene, start, goal, num_nodes=NODES, ompl=False)  # steps="auto", anytime
    assert isinstance(r.steps, int) and r.steps >= 1 and r.nodes[0] == 0


def test_ompl_solves_the_same_query_in_its_budget(query, fcl):
    scene, start, goal = query
    r = plan_arm_motion(Oracle(), scene, start, goal, num_nodes=NODES, seed=0, ompl=True, ompl_time=0.5)
    assert 0.4 <= r.ompl_time_s < 20.0 and r.ompl_milestones >= 2
    table = format_arm_plan(r)
    assert "| ours |" in table and "| Dijkstra |" in table and "| OMPL PRM* |" in table
    if r.ompl_path is None:
        assert r.ompl_cost == float("inf") and "no solution in the budget" in table
    else:
        assert np.allclose(r.ompl_path[0], start) and np.allclose(r.ompl_path[-1], goal)
        assert r.ompl_cost == pytest.approx(np.linalg.norm(np.diff(r.ompl_path, axis=0), axis=1).sum())
        assert not fcl.check(r.ompl_path).any()


# ------------------------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("bad, error, needle", [
    (np.zeros(6), ValueError, "7 joint angles"),
    (np.zeros((1, 7)), ValueError, "shape (1, 7)"),
    ([0.0] * 6 + [float("nan")], ValueError, "non-finite"),
    ([0.0] * 6 + [float("inf")], ValueError, "non-finite"),
    ([0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0], ValueError, "right_e1"),  # e1 is limited to [-0.05, 2.618]
    ("0,0,0,0,0,0,0", TypeError, "7 joint angles"),
    (None, TypeError, "7 joint angles"),
    (["a"] * 7, TypeError, "numbers"),
])
@pytest.mark.parametrize("which", ["start", "goal"])
def test_bad_start_or_goal_is_named(query, bad, error, needle, which):
    scene, start, goal = query
    args = {"start": start, "goal": goal, which: bad}
    with pytest.raises(error, match=which) as e:
        plan_arm_motion(Oracle(), scene, args["start"], args["goal"], num_nodes=NODES, ompl=False)
    assert needle in str(e.value)


@pytest.mark.parametrize("which", ["start", "goal"])
def test_start_or_goal_in_collision(query, colliding, which):
    scene, start, goal = query
    args = {"start": start, "goal": goal, which: colliding[0]}
    with pytest.raises(ValueError, match=f"{which} is in collision"):
        plan_arm_motion(Oracle(), scene, args["start"], args["goal"], num_nodes=NODES, ompl=False)


def test_start_and_goal_not_connected_suggests_more_nodes(query, colliding):
    _, a, b = colliding  # free, but their straight motion collides: a 2-node roadmap has no edge
    with pytest.raises(ValueError, match="not connected in the 2-node roadmap.*num_nodes=4"):
        plan_arm_motion(Oracle(), query[0], a, b, num_nodes=2, ompl=False)


@pytest.mark.parametrize("kwargs, error, needle", [
    ({"num_nodes": 1}, ValueError, "num_nodes"),
    ({"num_nodes": 10.5}, TypeError, "num_nodes"),
    ({"steps": 0}, ValueError, "steps"),
    ({"fallback": "rrt"}, ValueError, "fallback"),
    ({"ompl_time": 0.0}, ValueError, "ompl_time"),
    ({"ompl_time": float("nan")}, ValueError, "ompl_time"),
    ({"resolution": 0.0}, ValueError, "resolution"),
    ({"seed": "x"}, TypeError, "seed"),
])
def test_bad_options_are_named(query, kwargs, error, needle):
    scene, start, goal = query
    with pytest.raises(error, match=needle):
        plan_arm_motion(Oracle(), scene, start, goal, **{"ompl": True, **kwargs})


def test_bad_net_or_scene(query):
    scene, start, goal = query
    with pytest.raises(TypeError, match="net"):
        plan_arm_motion("grmpn-gat-baxter", scene, start, goal)
    with pytest.raises(TypeError, match="scene"):
        plan_arm_motion(Oracle(), scene.to_extra(), start, goal)


# ------------------------------------------------------------------------------------------------ helpers
def test_a_net_that_writes_no_logits_is_named(query):
    scene, start, goal = query
    with pytest.raises(TypeError, match="net must return the graph batch with 'logits'"):
        plan_arm_motion(lambda td: td, scene, start, goal, num_nodes=NODES, ompl=False)


def test_a_start_only_the_torch_checker_calls_colliding_gets_a_hint(query, fcl):
    """FCL-free but within the torch checker's margin: if the roadmap cannot connect it, the error says why."""
    from torchrl_grmpn.domains.baxter.checkers import torch_checker

    scene, _, goal = query
    chk = torch_checker("cpu")
    chk.set_scene(scene)
    q = fcl.arm.sample(300, np.random.default_rng(0))
    odd = q[~fcl.check(q) & chk.check(torch.from_numpy(q)).numpy()][0]
    with pytest.raises(ValueError, match="not connected.*start is free under FCL but the roadmap's conservative torch"):
        plan_arm_motion(Oracle(), scene, odd, goal, num_nodes=NODES, ompl=False)


def test_random_free_configuration_is_free_within_limits_and_seeded(query, fcl):
    scene = query[0]
    q = random_free_configuration(scene, 7)
    assert q.shape == (7,) and np.array_equal(q, random_free_configuration(scene, np.random.default_rng(7)))
    assert np.all(q >= fcl.arm.lower) and np.all(q <= fcl.arm.upper) and not fcl.check(q[None])[0]


def test_scene_json_round_trip_and_bad_files(query, tmp_path):
    scene = query[0]
    back = load_scene(save_scene(scene, tmp_path / "s.json"))
    for k in ("box_center", "box_half", "box_yaw", "cyl_center", "cyl_radius", "cyl_half"):
        assert np.array_equal(getattr(back, k), getattr(scene, k))
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ValueError, match="not JSON"):
        load_scene(tmp_path / "bad.json")
    (tmp_path / "other.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ValueError, match="grmpn-baxter-scene"):
        load_scene(tmp_path / "other.json")
    obj = json.loads((tmp_path / "s.json").read_text())
    obj["box_half"] = obj["box_half"][:-1]
    (tmp_path / "short.json").write_text(json.dumps(obj))
    with pytest.raises(ValueError, match="disagree"):
        load_scene(tmp_path / "short.json")


def _gif(path, frames=None):
    from PIL import Image

    assert path.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    with Image.open(path) as im:
        assert im.format == "GIF" and im.is_animated
        if frames is not None:
            assert im.n_frames == frames
    assert not [p.name for p in path.parent.iterdir() if ".tmp" in p.name]  # written atomically


def test_arm_gif_is_a_valid_animation(query, oracle_plan, tmp_path):
    from torchrl_grmpn.report.plots.baxter_plot import resample_path, write_arm_gif

    out = tmp_path / "arm.gif"
    out.write_bytes(b"old")
    assert write_arm_gif(query[0], oracle_plan.path, out, frames=6, dpi=40, optimal=oracle_plan.dijkstra_path) == out
    _gif(out, frames=6)
    q = resample_path(oracle_plan.path, 9)
    assert np.array_equal(q[0], oracle_plan.path[0]) and np.allclose(q[-1], oracle_plan.path[-1])
    step = np.linalg.norm(np.diff(q, axis=0), axis=1)
    assert step.max() <= oracle_plan.cost / 8 + 1e-9  # equal arc length (chords never longer)


# ------------------------------------------------------------------------------------------------ the CLI
@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    from torchrl_grmpn.checkpoints import build_model, save_model

    spec = {"_target_": "torchrl_grmpn.modules.GrMPN", "variant": "gat", "hidden": 8, "steps": 3, "pos_dim": 7,
            "node_inputs": "config", "node_encoder": "mlp"}
    return save_model(tmp_path_factory.mktemp("ckpt") / "net.pt", build_model(spec), spec)


def _run(capsys, *argv):
    try:
        rc = main(["--quiet", *argv])
    except SystemExit as e:
        rc = e.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def _angles(q):
    return ",".join(f"{v:.17g}" for v in q)


def test_cli_plans_on_a_checkpoint_and_prints_the_comparison(capsys, query, checkpoint, tmp_path):
    scene, start, goal = query
    save_scene(scene, tmp_path / "scene.json")
    rc, out, err = _run(capsys, "plan-arm", "--checkpoint", str(checkpoint), "--scene", str(tmp_path / "scene.json"),
                        "--start", _angles(start), "--goal", _angles(goal), "--nodes", str(NODES),
                        "--ompl-time", "0.3", "--fallback", "dijkstra", "--gif", str(tmp_path / "arm.gif"),
                        "--frames", "5", "--figure", str(tmp_path / "arm.png"))
    assert rc == 0, err
    assert "| planner | cost | excess | time [s] | note |" in out
    assert "| ours |" in out and "| Dijkstra |" in out and "| OMPL PRM* |" in out
    _gif(tmp_path / "arm.gif", frames=5)
    assert (tmp_path / "arm.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_random_scene_json_output(capsys, checkpoint, tmp_path):
    rc, out, err = _run(capsys, "plan-arm", "--checkpoint", str(checkpoint), "--scene-seed", "2", "--seed", "1",
                        "--nodes", str(NODES), "--no-ompl", "--json", "--save-scene", str(tmp_path / "s.json"))
    assert rc in (0, 1), err
    res = json.loads(out)
    assert res["nodes"][0] == 0 and res["num_nodes"] == NODES and res["ompl_cost"] is None
    assert len(res["start"]) == 7 and len(res["path"]) == len(res["nodes"]) and res["path"][0] == res["start"]
    assert load_scene(tmp_path / "s.json").num_obstacles == random_scene(np.random.default_rng(2)).num_obstacles


@pytest.mark.parametrize("args, needle", [
    (["--start", "1,2"], "--start '1,2': expected 7"),
    (["--goal", "a,b,c,d,e,f,g"], "--goal 'a,b,c,d,e,f,g'"),
    (["--start", "0,0,0,3,0,0,0"], "right_e1"),
    (["--nodes", "1"], "--nodes 1"),
    (["--scene", "missing.json"], "--scene 'missing.json'"),
])
def test_cli_errors_are_one_line(capsys, checkpoint, args, needle):
    rc, _, err = _run(capsys, "plan-arm", "--checkpoint", str(checkpoint), "--no-ompl", "--nodes", "20", *args)
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("grmpn plan-arm: error:"), err
    assert needle in lines[0], lines[0]


def test_cli_unconnected_query_suggests_more_nodes(capsys, query, checkpoint, colliding, tmp_path):
    _, a, b = colliding
    save_scene(query[0], tmp_path / "scene.json")
    rc, _, err = _run(capsys, "plan-arm", "--checkpoint", str(checkpoint), "--scene", str(tmp_path / "scene.json"),
                      "--start", _angles(a), "--goal", _angles(b), "--nodes", "2", "--no-ompl")
    assert rc == 2 and "not connected" in err and "--nodes 4" in err


def test_arm_plan_summary_is_json_ready(oracle_plan):
    s = oracle_plan.summary()
    assert isinstance(oracle_plan, ArmPlan) and s["reached"] is True and s["nodes"][0] == 0
    json.dumps(s)


# ------------------------------------------------------------------------------------- the shipped planner
@pytest.mark.parametrize("name, anytime", [("grmpn-gat-baxter", True), ("grmpn-bf-baxter", False)])
def test_the_shipped_baxter_planner_plans_on_a_fresh_scene(name, anytime):
    """The shipped Baxter planners load, and on a scene no dataset holds plan motions that FCL passes."""
    net = tg.load_pretrained(name)
    assert net.anytime is anytime and net.pos_dim == 7
    scene = random_scene(np.random.default_rng(123))
    rng = np.random.default_rng(7)
    for seed in range(3):
        start, goal = random_free_configuration(scene, rng), random_free_configuration(scene, rng)
        res = plan_arm_motion(net, scene, start, goal, num_nodes=300, seed=seed, ompl=False)
        assert res.learned_reached and res.learned_collision_free and res.fallback is None
        assert res.nodes[0] == 0 and res.nodes[-1] == 1
        assert 0 <= res.excess <= 0.1  # Succ's rule: within 0.1 of Dijkstra's cost on the same roadmap
