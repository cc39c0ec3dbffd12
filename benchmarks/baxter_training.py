"""Where a Table 5 (Baxter) training update and validation pass spend their time.

Usage: ``python benchmarks/baxter_training.py [--quick] [--threads 2] [--preset t5_mlp_grmpn_gat_baxter ...]
[--batch 32] [--steps 20] [--repeat 3]``.

For each preset (default: the GrMPN-GAT and GrMPN-GN rows with the MLP node encoder) on roadmaps of the
``baxter`` env preset (generated when missing: 300-node training roadmaps, PRM*'s k nearest in 7-D):

- one optimizer update at ``--batch`` (forward, backward, step), split into the node encoder over the
  joint chain, the processing steps and the loss, from the torch profiler's module records;
- fetching a batch from the memmapped dataset;
- the validation pass over the 20 validation roadmaps (Acc and the greedy rollouts of Succ / Diff);
- a forward over 8 of the ~1,200-node test roadmaps.

``--quick`` uses 40-node roadmaps, batch 4 and one repeat, to check that the script runs.
"""
import argparse
import tempfile
import time

if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--preset", nargs="+", default=["t5_mlp_grmpn_gat_baxter", "t5_mlp_grmpn_gn_baxter"])
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--steps", type=int, default=None, help="processing steps (default: the preset's)")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--data", default=None, help="an existing baxter dataset (default: the preset's root)")
    a = p.parse_args()
    import torch
    from hydra.utils import instantiate

    from torchrl_grmpn import data as tg_data
    from torchrl_grmpn.trainers.build import load_splits
    from torchrl_grmpn.trainers.config import compose
    from torchrl_grmpn.trainers.evaluation import evaluate_planner
    from torchrl_grmpn.trainers.imitation import as_graph_batch

    torch.set_num_threads(a.threads)
    tmp = tempfile.TemporaryDirectory()
    batch, repeat = (4, 1) if a.quick else (a.batch, a.repeat)
    for preset in a.preset:
        cfg = compose([f"trainer={preset}"])
        if a.quick:
            cfg.env.root = f"{tmp.name}/baxter"
            cfg.env.params.num_nodes, cfg.env.params.num_starts = 40, 5
            cfg.env.splits = {"train": 8, "val": 4, "test": 2}
            cfg.env.split_params = {"test": {"num_nodes": 80}}
        elif a.data:
            cfg.env.root = a.data
        if a.steps is not None:
            cfg.model.steps = a.steps
        splits = load_splits(cfg.env, ("train", "val", "test"))
        train = splits["train"]
        val, test = as_graph_batch(splits["val"], "val"), as_graph_batch(splits["test"], "test")
        torch.manual_seed(0)
        net = instantiate(cfg.model, _convert_="all")
        loss = instantiate(cfg.loss)(net)
        opt = torch.optim.RMSprop(net.parameters(), lr=1e-3)

        t = time.perf_counter()
        for _ in range(repeat):
            b = as_graph_batch(train[torch.randperm(len(train))[:batch]], "train")
        fetch = (time.perf_counter() - t) / repeat

        def update():
            out = loss(b)
            opt.zero_grad()
            out["loss_imitation"].backward()
            opt.step()

        update()  # warm-up
        times = []
        for _ in range(repeat):
            t = time.perf_counter()
            update()
            times.append(time.perf_counter() - t)
        with torch.profiler.profile(activities=[torch.profiler.ProfilerActivity.CPU]) as prof:
            with torch.profiler.record_function("forward"):
                out = loss(b)
            opt.zero_grad()
            with torch.profiler.record_function("backward"):
                out["loss_imitation"].backward()
        by_name = {e.key: e.cpu_time_total / 1e6 for e in prof.key_averages()}
        with torch.no_grad():
            enc = net.module.node_encoder if hasattr(net, "module") else None
            t = time.perf_counter()
            if enc is not None:
                enc(b["graph", "pos"].float())
            t_enc = time.perf_counter() - t
        t = time.perf_counter()
        m = evaluate_planner(net, val, batch_size=64, threshold=0.1)
        t_val = time.perf_counter() - t
        with torch.no_grad():
            t = time.perf_counter()
            net(test[: min(8, len(test))].clone(), history=False)
            t_test = time.perf_counter() - t
        K = int(b["graph", "nbr"].shape[-1])
        deg = float(b["graph", "nbr_mask"].sum(-1).float()[b["graph", "node_mask"]].mean())
        print(f"{preset} (batch {batch}, k = {cfg.model.steps}, {b['graph', 'pos'].shape[1]} nodes, "
              f"K = {K} slots, mean degree {deg:.1f}, {a.threads} threads):")
        print(f"  update {min(times):.2f} s (best of {repeat}); profiled forward {by_name.get('forward', 0):.2f} s, "
              f"backward {by_name.get('backward', 0):.2f} s; node encoder forward {t_enc * 1e3:.1f} ms")
        print(f"  batch fetch {fetch * 1e3:.1f} ms; validation pass ({len(val)} roadmaps) {t_val:.2f} s; "
              f"forward on {min(8, len(test))} test roadmaps ({test['graph', 'pos'].shape[1]} nodes) {t_test:.2f} s")
        print(f"  ops by self time: " + ", ".join(
            f"{e.key} {e.self_cpu_time_total / 1e6:.2f} s"
            for e in sorted(prof.key_averages(), key=lambda e: -e.self_cpu_time_total)[:6]))
    tmp.cleanup()
