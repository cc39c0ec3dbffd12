"""``grmpn plan-arm --checkpoint m.pt [--scene s.json | --scene-seed 0] [--start q --goal q]``: one arm motion."""
from __future__ import annotations

import json
import logging
from typing import Sequence

import numpy as np

from torchrl_grmpn.cli.common import command_error, command_parser, load_net, positive_float, steps_arg
from torchrl_grmpn.domains.baxter.scene import random_scene
from torchrl_grmpn.domains.baxter.scene_file import load_scene, save_scene
from torchrl_grmpn.planning import format_arm_plan, plan_arm_motion, random_free_configuration
from torchrl_grmpn.report.plots.baxter_plot import plot_arm_motion, write_arm_gif
from torchrl_grmpn.report.plots.figures import save_figure

__all__ = ["main"]

log = logging.getLogger(__name__)


def _joint_angles(text: str, arg: str) -> list[float] | None:
    """``--start`` / ``--goal``: 7 comma-separated joint angles (radians), or ``random`` (``None``)."""
    if text.strip().lower() == "random":
        return None
    parts = [t for t in text.replace(" ", ",").split(",") if t]
    try:
        values = [float(t) for t in parts]
    except ValueError:
        raise ValueError(f"{arg} {text!r}: expected 7 comma-separated joint angles in radians, or random") from None
    if len(values) != 7:
        raise ValueError(f"{arg} {text!r}: expected 7 comma-separated joint angles, got {len(values)}")
    return values


def main(argv: Sequence[str]) -> int:
    """``grmpn plan-arm --checkpoint m.pt [--scene s.json | --scene-seed 0] [--start q --goal q]``: one arm motion."""
    p = command_parser(
        "grmpn plan-arm",
        "Plan a Baxter right-arm motion with a trained planner: build a PRM* roadmap holding --start and --goal "
        "in a scene, follow the planner's greedy policy, check the motion with FCL at the edge resolution, and "
        "print its cost and time beside Dijkstra on the same roadmap and OMPL's PRM* on the same query (a "
        "wall-time budget). Joint angles are in radians, right_s0 ... right_w2. Exit status 0: a collision-free "
        "motion reaching the goal (the planner's, or Dijkstra's with --fallback dijkstra); 1: the planner missed "
        "the goal or its motion collides; 2: an error (bad joint angles, start or goal in collision, start and "
        "goal not connected in the roadmap, unreadable scene or checkpoint).",
        ["grmpn plan-arm --checkpoint runs/baxter/best.pt --scene-seed 3 --start random --goal random",
         "grmpn plan-arm --checkpoint runs/baxter/best.pt --scene scene.json "
         "--start 0,-0.5,0,1,0,0.5,0 --goal 0.8,-0.3,0,1.2,0,0.4,0 --nodes 1200 --ompl-time 10 --gif arm.gif",
         "grmpn plan-arm --checkpoint runs/baxter/best.pt --scene-seed 0 --save-scene scene.json --no-ompl --json"])
    p.add_argument("--checkpoint", required=True, help="a model file (best.pt / final.pt) or a pretrained name")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scene", metavar="FILE.json", help="a scene file (written by --save-scene)")
    where.add_argument("--scene-seed", type=int, default=0, metavar="S",
                       help="draw a random scene with this seed (default 0) when no --scene is given")
    p.add_argument("--tables", type=int, choices=(1, 2), default=2, help="tables of a random scene")
    p.add_argument("--start", default="random", help="7 comma-separated joint angles, or random (default)")
    p.add_argument("--goal", default="random", help="7 comma-separated joint angles, or random (default)")
    p.add_argument("--seed", type=int, default=0, help="seed of the roadmap, random start / goal and OMPL")
    p.add_argument("--nodes", type=int, default=1200, help="roadmap nodes, start and goal included (default 1200)")
    p.add_argument("--steps", type=steps_arg, default="auto",
                   help="processing steps: an int, or auto (chosen from the roadmap; default)")
    p.add_argument("--no-anytime", action="store_true",
                   help="use the last step's moves only (default: keep at every node the best move any step found)")
    p.add_argument("--fallback", choices=("dijkstra",), default=None,
                   help="return Dijkstra's motion (flagged) when the planner's misses the goal or collides")
    ompl = p.add_mutually_exclusive_group()
    ompl.add_argument("--ompl-time", type=positive_float, default=10.0, metavar="SECONDS",
                      help="OMPL PRM*'s wall-time budget on the same query (default 10)")
    ompl.add_argument("--no-ompl", action="store_true", help="skip the OMPL comparison")
    p.add_argument("--device", default="cpu", help="device of the torch collision checker")
    p.add_argument("--figure", metavar="OUT.png", help="draw the scene and the arm along the motion")
    p.add_argument("--gif", metavar="OUT.gif", help="write an animated GIF of the arm along the motion")
    p.add_argument("--frames", type=int, default=40, help="GIF frames, evenly spaced along the motion (default 40)")
    p.add_argument("--save-scene", metavar="FILE.json", help="write the scene used (to plan in it again)")
    p.add_argument("--json", action="store_true", help="print JSON (the result's scalars, start, goal, path)")
    argv, merged = list(argv), []
    while argv:  # "--start -0.5,..." would read as an option: keep a value with its flag
        arg = argv.pop(0)
        merged.append(f"{arg}={argv.pop(0)}" if arg in ("--start", "--goal") and argv else arg)
    a = p.parse_args(merged)
    if a.nodes < 2:
        raise ValueError(f"--nodes {a.nodes}: a roadmap needs at least 2 nodes (the start and the goal)")
    if a.frames < 1:
        raise ValueError(f"--frames {a.frames}: expected a positive number of frames")
    start, goal = _joint_angles(a.start, "--start"), _joint_angles(a.goal, "--goal")
    net = load_net(a.checkpoint)
    if a.scene is not None:
        try:
            scene = load_scene(a.scene)
        except (OSError, ValueError) as err:
            raise ValueError(f"--scene {a.scene!r}: {command_error(err)}") from err
    else:
        scene = random_scene(np.random.default_rng(a.scene_seed), n_tables=a.tables)
    rng = np.random.default_rng(a.seed)
    for name, value in (("--start", start), ("--goal", goal)):
        if value is None:
            q = random_free_configuration(scene, rng, device=a.device)
            log.info("%s random: %s", name, ",".join(f"{v:.4f}" for v in q))
            if name == "--start":
                start = q
            else:
                goal = q
    if a.save_scene:
        log.info("scene: %s", save_scene(scene, a.save_scene))
    try:
        res = plan_arm_motion(net, scene, start, goal, num_nodes=a.nodes, seed=rng, steps=a.steps,
                              anytime=not a.no_anytime, ompl=not a.no_ompl, ompl_time=a.ompl_time,
                              fallback=a.fallback, device=a.device)
    except ValueError as err:  # the library names its arguments; --nodes is num_nodes
        raise ValueError(str(err).replace("num_nodes=", "--nodes ")) from err
    title = ("Dijkstra's motion (the planner's failed)" if res.fallback else
             f"planner's motion, cost {res.cost:.3f} (Dijkstra {res.dijkstra_cost:.3f})")
    if a.figure:
        ax = plot_arm_motion(scene, res.path, optimal=res.dijkstra_path, title=title,
                             kind="optimal" if res.fallback else "greedy")
        log.info("figure: %s", save_figure(ax.figure, a.figure))
    if a.gif:
        log.info("animation: %s", write_arm_gif(scene, res.path, a.gif, frames=a.frames, title=title,
                                                optimal=None if res.fallback else res.dijkstra_path))
    if a.json:
        out = {**res.summary(), "start": [float(v) for v in np.asarray(start)],
               "goal": [float(v) for v in np.asarray(goal)], "path": res.path.tolist()}
        print(json.dumps(out, default=float))
    else:
        print(format_arm_plan(res))
        print(f"motion: {len(res.path)} configurations, {res.checked_states} states checked with FCL"
              + (f"; figure {a.figure}" if a.figure else "") + (f"; animation {a.gif}" if a.gif else ""))
    return 0 if res.success else 1
