"""Network vs optimal AUC per tier with block-bootstrap 95% intervals and the count of distinct signals.

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/group_delay_smoke_auc.py CKPT [overrides ...]

e.g. ``outputs/g17smoke/checkpoints/final.ckpt experiment=smoke injection.per=epoch
data.n_test_per_tier=2000``: the test set of those overrides (built if missing), the optimal detector
of ``physics`` (its delay must be the set's), 1,000 bootstrap resamples of the set's blocks (pulsars).
A measurement for docs/group_delay.md, not a speed claim.
"""

from __future__ import annotations

import sys

import numpy as np


def main(ckpt: str, overrides: list[str], n_boot: int = 1000) -> None:
    from axionml.commands.common import physics_settings
    from axionml.config import compose_config
    from axionml.data.build import ensure_curve_set, load_spec
    from axionml.data.curves import CurveSet
    from axionml.evaluate.metrics import roc_auc
    from axionml.evaluate.scoring import (
        load_model,
        network_scores,
        optimal_detector,
        signal_model_for,
        tier_optimal_scores,
    )

    cfg = compose_config([f"ckpt={ckpt}", *overrides])
    spec = load_spec(cfg.data)
    curves = CurveSet.load(ensure_curve_set(cfg, "test"))
    model = signal_model_for(physics_settings(cfg), curves, spec.edge_margin_channels)
    detector = optimal_detector(model, str(curves.attrs["snr_definition"]),
                                int(cfg.evaluate.optimal.offsets_per_channel),
                                curves)
    net = network_scores(load_model(ckpt), curves.x, mask=curves.mask)
    corr = detector.correlations(curves.x)
    rng = np.random.default_rng(0)
    print(f"test set: {len(curves)} curves, delay {curves.attrs.get('delay', 'paper')}, injection per "
          f"{curves.attrs['injection_per']}, bank {detector.bank.n_templates} templates")
    print("| tier | n | distinct signals | network AUC [95%] | optimal AUC [95%] | network − optimal [95%] |")
    print("|---|---|---|---|---|---|")
    for index, (tier, (low, high)) in enumerate(spec.tiers.items()):
        mask = curves.tier == index
        labels = curves.label[mask]
        opt = tier_optimal_scores(detector, curves, mask, float(low), float(high), corr)
        scores = {"net": net[mask], "opt": opt}
        blocks = curves.block[mask]
        sig = labels == 1
        distinct = len({(a, b) for a, b in zip(curves.m_a_ev[mask][sig], curves.inv_fa_gev[mask][sig])})
        units = np.unique(blocks)
        members = [np.flatnonzero(blocks == u) for u in units]
        boot = {"net": [], "opt": [], "diff": []}
        for _ in range(n_boot):
            idx = np.concatenate([members[i] for i in rng.integers(0, units.size, units.size)])
            if labels[idx].min() == labels[idx].max():
                continue
            a, b = roc_auc(labels[idx], scores["net"][idx]), roc_auc(labels[idx], scores["opt"][idx])
            boot["net"].append(a)
            boot["opt"].append(b)
            boot["diff"].append(a - b)
        point = {k: roc_auc(labels, v) for k, v in scores.items()}
        ci = {k: np.percentile(v, [2.5, 97.5]) for k, v in boot.items()}
        print(f"| {tier} [{low:g}, {high:g}) | {mask.sum()} | {distinct} | {point['net']:.4f} "
              f"[{ci['net'][0]:.4f}, {ci['net'][1]:.4f}] | {point['opt']:.4f} "
              f"[{ci['opt'][0]:.4f}, {ci['opt'][1]:.4f}] | "
              f"{point['net'] - point['opt']:+.4f} [{ci['diff'][0]:+.4f}, {ci['diff'][1]:+.4f}] |")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
