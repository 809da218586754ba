"""Sweeps: the Optuna search space keeps lr_end <= lr; joblib and submitit launchers run real sweeps."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import yaml

from axionml.config import conf_dir, repo_root

optuna = pytest.importorskip("optuna")


def _hydra_cfg(*overrides: str):
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose("config", overrides=list(overrides), return_hydra_config=True)


def test_optuna_search_space_never_proposes_lr_end_above_lr():
    from axionml.training.search_space import END_RATIO, LR, medium_lr_schedule

    study = optuna.create_study(direction="maximize",
                                sampler=optuna.samplers.TPESampler(seed=0, n_startup_trials=4))
    ratios = []
    for _ in range(60):
        trial = study.ask()
        medium_lr_schedule(None, trial)
        lr, lr_end = trial.params["stage.protocol.medium.lr"], trial.params["stage.protocol.medium.lr_end"]
        assert LR[0] <= lr <= LR[1]
        assert lr_end <= lr
        assert lr_end == pytest.approx(lr * trial.params["+search.medium_lr_end_ratio"], rel=1e-12)
        ratios.append(lr_end / lr)
        study.tell(trial, 1.0 - abs(lr - 1e-3))        # a landscape for TPE to follow after its start-up
    assert min(ratios) >= END_RATIO[0] * (1 - 1e-12)
    assert max(ratios) > 0.5 and min(ratios) < 0.3         # the ratio range is really searched


def test_sweeper_and_launcher_configs_compose():
    cfg = _hydra_cfg("hydra/sweeper=optuna_medium", "hydra/launcher=slurm")
    sweeper, launcher = cfg.hydra.sweeper, cfg.hydra.launcher
    assert sweeper.custom_search_space == "axionml.training.search_space.medium_lr_schedule"
    assert not any(key.startswith("stage.protocol") for key in sweeper.params)   # lr/lr_end only via the function
    assert launcher._target_.endswith("submitit_launcher.SlurmLauncher")
    assert launcher.tasks_per_node == 1 and launcher.timeout_min > 0
    assert _hydra_cfg("hydra/launcher=joblib").hydra.launcher._target_.endswith("JoblibLauncher")


def _tiny_sweep_args(tmp_path) -> list[str]:
    return ["experiment=smoke", "stage=pretrain", f"paths.root_dir={tmp_path}", f"paths.data_dir={tmp_path}/data",
            "observation.channels_per_tile=4", "data.n_pretrain_pairs=48", "data.n_workers=1",
            "stage.protocol.pretrain.max_epochs=1", "trainer.limit_train_batches=2",
            "trainer.enable_progress_bar=false", f"hydra.sweep.dir={tmp_path / 'sweep'}"]


def _run_sweep(tmp_path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "AXIONML_ROOT": str(tmp_path), "AXIONML_DATA_DIR": str(tmp_path / "data"),
           "OMP_NUM_THREADS": "1", "PYTHONPATH": os.pathsep.join([str(repo_root() / "src"),
                                                                  os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, str(repo_root() / "train.py"), "-m", *_tiny_sweep_args(tmp_path), *args],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=900, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


@pytest.mark.slow
def test_joblib_launcher_runs_a_two_job_sweep(tmp_path):
    _run_sweep(tmp_path, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "model.dropout=0.2,0.4")
    sweep = tmp_path / "sweep"
    dropouts = set()
    for job in ("0", "1"):
        assert (sweep / job / "checkpoints" / "final.ckpt").is_file()
        dropouts.add(yaml.safe_load((sweep / job / ".hydra" / "config.yaml").read_text())["model"]["dropout"])
    assert dropouts == {0.2, 0.4}
    launcher = yaml.safe_load((sweep / "multirun.yaml").read_text())["hydra"]["launcher"]
    assert launcher["_target_"].endswith("JoblibLauncher")


@pytest.mark.slow
@pytest.mark.parametrize("launcher", ["joblib", "submitit_local"])
def test_optuna_sweeper_runs_under_the_launcher(tmp_path, launcher):
    extra = ["hydra.launcher.n_jobs=2"] if launcher == "joblib" else ["hydra.launcher.timeout_min=15"]
    _run_sweep(tmp_path, "hydra/sweeper=optuna_medium", "hydra.sweeper.n_trials=2", "hydra.sweeper.n_jobs=2",
               f"hydra/launcher={launcher}", *extra)
    sweep = tmp_path / "sweep"
    results = yaml.safe_load((sweep / "optimization_results.yaml").read_text())
    best = results["best_params"]
    assert best["stage.protocol.medium.lr_end"] <= best["stage.protocol.medium.lr"]
    assert 0.0 <= results["best_value"] <= 1.0
    for job in ("0", "1"):
        stage = yaml.safe_load((sweep / job / ".hydra" / "config.yaml").read_text())["stage"]["protocol"]["medium"]
        assert stage["lr_end"] <= stage["lr"]
        assert (sweep / job / "checkpoints" / "final.ckpt").is_file()
