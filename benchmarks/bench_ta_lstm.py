"""TA-LSTM cost: training with the default config, and the network's share of a navigation step.

Run: .venv/bin/python benchmarks/bench_ta_lstm.py [--skip-training] [--steps N]

Budgets: `geomagnav train` with the geomagnav preset (the paper's hyper-parameters, compiled fit; both
networks, survey data included) <= 120 s on this 2-core machine, <= 60 s for each network; the network
adds <= 2 ms per navigation step (attention-dr step minus gradient-2d step on paper-clean, and the
one-window prediction, timed beside PyTorch's eager and traced forward of the same network). One training batch (20 windows: forward, autograd backward, Adam step) is timed
for each network, eager and compiled side by side (the compiled build is made, or read from its cache,
before timing; the seconds that took are printed). The machine may be shared: the load average is
printed beside the timings.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np


def bench_training() -> dict:
    """Wall seconds of `train_and_save` with the default config and the ablation, as `geomagnav
    train` runs it: the whole command, and each network's survey, fit and calibration."""
    from geomagnav.sim.scenario import load_scenario
    from geomagnav.learning.config import load_training_config
    from geomagnav.learning.training import train_and_save

    cfg = load_training_config(preset="geomagnav")
    spec = load_scenario(cfg.data.base_scenario).spec
    with tempfile.TemporaryDirectory() as directory:
        t0 = time.perf_counter()
        results = train_and_save(cfg, spec, directory, progress=False)
        out = {"train_wall_s": time.perf_counter() - t0}
    for stem, res in results.items():
        out.update({f"{stem}_{k}_s": v for k, v in res.timings.items()})
    out["windows"] = results["model"].meta.metrics["windows"]["fit"]
    return out


def bench_batch(n: int) -> dict:
    """ms per training step on one batch of 20 windows (eq 32 forward, autograd backward, fused
    Adam step), with and without attention, eager and compiled as the fit compiles it."""
    import torch

    from geomagnav.learning.config import TrainingConfig
    from geomagnav.learning.ta_lstm import TALSTM, masked_mse
    from geomagnav.learning.training import _fit_forward, compile_unavailable

    x, y, target = torch.randn(20, 20, 6), torch.randn(20, 20, 2), torch.randn(20, 20, 2)
    mask = torch.rand(20, 20) > 0.1
    steps, builds = {}, {}
    variants = [("", False)] + ([] if compile_unavailable() else [("_compiled", True)])
    for suffix, compiled in variants:
        for key, attention in ((f"batch{suffix}_ms", True), (f"batch_no_attention{suffix}_ms", False)):
            torch.manual_seed(0)
            model = TALSTM(6, 20, 20, attention=attention)
            forward = _fit_forward(model, TrainingConfig(attention=attention, compile=compiled))
            opt = torch.optim.Adam(model.parameters(), lr=0.005, fused=True)

            def step(forward=forward, opt=opt):
                opt.zero_grad()
                masked_mse(forward(x, y), target, mask).backward()
                opt.step()

            t0 = time.perf_counter()
            step()
            builds[key.replace("_ms", "_first_step_s")] = time.perf_counter() - t0
            steps[key] = step
    best = dict.fromkeys(steps, np.inf)
    for _ in range(3):  # interleaved, best of three
        for key, step in steps.items():
            for _ in range(10):
                step()
            t0 = time.perf_counter()
            for _ in range(n):
                step()
            best[key] = min(best[key], (time.perf_counter() - t0) / n * 1e3)
    return {**best, **builds}


def bench_forward(n: int) -> dict:
    """ms per one-window prediction: the `Predictor` (the compiled kernel, with the anchor frame,
    normalisation and unit conversions; alone and with the mirror average, two kernel calls),
    beside PyTorch on the same network and window: eager under inference mode, and a traced,
    frozen TorchScript graph (the `Predictor` before the kernel)."""
    import warnings

    import torch

    from geomagnav.learning.io import load_model
    from geomagnav.learning.navigators import Predictor

    model, meta = load_model(None)[:2]
    model.eval()
    p = Predictor(model.state_dict(), meta)
    T, F = meta.window, meta.n_features
    rng = np.random.default_rng(0)
    x = rng.normal(size=(T, F)) * meta.feature_std + meta.feature_mean
    y = rng.uniform(0, 360, T)
    xt, yt = torch.randn(1, T, F), torch.randn(1, T, 2)

    class Unit(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.m = model

        def forward(self, a, b):
            out = self.m(a, b)
            return out.unit, out.alpha, out.beta

    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        graph = torch.jit.freeze(torch.jit.trace(Unit().eval(), (xt, yt), check_trace=False))

    def eager():
        with torch.inference_mode():
            model(xt, yt)

    def traced():
        with torch.no_grad():
            graph(xt, yt)

    out = {}
    for key, f in (("forward_ms", lambda: p(x, y)), ("forward_mirror_average_ms", lambda: p(x, y, mirror_average=True)),
                   ("torch_eager_forward_ms", eager),
                   ("torch_traced_forward_ms", traced)):
        for _ in range(20):
            f()
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        out[key] = (time.perf_counter() - t0) / n * 1e3
    return out


def bench_steps(repeats: int) -> dict:
    from geomagnav.sim.scenario import load_scenario
    from geomagnav.core.registry import get_navigator
    from geomagnav.sim.mission import mission_generators, run_mission

    sc = load_scenario("paper-clean")
    out = {}
    for method in ("gradient-2d", "attention-dr"):
        best = np.inf
        for seed in range(repeats):
            g = mission_generators(seed)
            nav = get_navigator(method, sc.method_params(method), g["navigator"])
            t0 = time.perf_counter()
            r = run_mission(sc.spec, nav, generators=g)
            best = min(best, (time.perf_counter() - t0) / max(r.steps, 1) * 1e3)
        out[f"{method}_step_ms"] = best
    out["network_added_ms"] = out["attention-dr_step_ms"] - out["gradient-2d_step_ms"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-training", action="store_true")
    ap.add_argument("--steps", type=int, default=500, help="forward passes timed")
    args = ap.parse_args()
    import torch

    torch.set_num_threads(1)
    results = {"load_before": os.getloadavg()[0]}
    if not args.skip_training:
        results.update(bench_training())
    results.update(bench_batch(100))
    results.update(bench_forward(args.steps))
    results.update(bench_steps(5))
    results["load_after"] = os.getloadavg()[0]
    for k, v in results.items():
        print(f"{k:36s} {v:10.3f}" if isinstance(v, float) else f"{k:36s} {v:10d}")
    if "train_wall_s" in results:
        stems = ("model", "model-no-attention")
        with_survey = max(results[f"{s}_total_s"] for s in stems)
        own = max(results[f"{s}_total_s"] - results[f"{s}_survey_data_s"] for s in stems)
        print(f"training <= 120 s: {'yes' if results['train_wall_s'] <= 120 else 'NO'} (both networks, survey "
              f"data, fit and calibration); each network <= 60 s: {'yes' if own <= 60 else 'NO'} ({own:.1f} s "
              f"its own fit and calibration; {with_survey:.1f} s with the survey both share: "
              f"{'yes' if with_survey <= 60 else 'NO'})")
    print(f"network <= 2 ms per step: {'yes' if results['network_added_ms'] <= 2.0 else 'NO'}")


if __name__ == "__main__":
    main()
