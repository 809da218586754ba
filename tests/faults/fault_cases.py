"""The bad-input table: every command, generated from (field, kind) rows, not written one by one.

A :class:`Case` is one command line that must fail safely: exit status 2 (or another non-zero
status where :attr:`Case.exit_codes` allows it), exactly one line on stderr that names
:attr:`Case.field`, and no new file anywhere under the test's folders (outputs, data, Hydra run
folders).  ``klass`` is the robustness class the case probes:

1. code execution from a checkpoint (a ``_target_`` read from the file must never be called);
2. tracebacks (files, paths, the environment: what a library raises deep inside);
3. settings checked only after expensive work or after outputs are written;
4. messages that must name the right field (ordinary value checks);
5. stale or lost data (covered by ``test_stale_and_lost.py``; no rows here).

Placeholders in overrides (``{ckpt}``, ``{good_h5}``, ``{file}``, ...) are filled by the runner
(``test_bad_input.py``) with files it creates in the test's folder (see ``fault_files.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: Bad values of each kind of setting.  ``null`` is Hydra's None.
BAD_VALUES: dict[str, tuple[str, ...]] = {
    "pos_float": ("0", "-1", "nan", "inf", "abc", "null"),
    "nonneg_float": ("-1", "nan", "abc"),
    "finite_float": ("nan", "inf", "abc"),
    "fraction": ("-0.1", "1.5", "nan", "abc"),
    "pos_int": ("0", "-3", "2.5", "abc", "null"),
    "nonneg_int": ("-1", "1.5", "abc"),
    "choice": ("bogus", "null", "1"),
    "bool": ("maybe", "2"),
}

#: Cheap, valid settings each command starts from (a case adds its bad overrides after them).
SMOKE_SMALL = ("experiment=smoke", "data.n_per_tier=64", "data.n_test_per_tier=16", "data.n_pretrain_pairs=16",
               "data.n_workers=1", "observation.epochs_per_block=16")
EVALUATE_SMALL = ("evaluate.optimal.offsets_per_channel=2", "evaluate.optimal.fitting_factor_draws=20",
                  "evaluate.efficiency.n_signal_per_point=10", "evaluate.efficiency.n_null=40",
                  "evaluate.efficiency.snr_step=4", "evaluate.negative_control.n_curves=20",
                  "evaluate.ensemble.n_epochs=40", "evaluate.ensemble.min_epochs=10")
TRAIN_SMALL = ("experiment=smoke", "observation.channels_per_tile=4", "data.n_per_tier=48", "data.n_test_per_tier=16",
               "data.n_pretrain_pairs=24", "data.n_workers=1", "observation.epochs_per_block=16",
               "datamodule.batch_size=16", "trainer.limit_train_batches=2", "trainer.enable_progress_bar=false",
               "stage=pretrain", "stage.protocol.pretrain.max_epochs=1")
SMALL_DATA_ABLATION = ("experiment=smoke", "data.n_test_per_tier=16", "data.n_workers=1",
                       "observation.epochs_per_block=16", "evaluate.optimal.offsets_per_channel=2")
TRAIN_REALDATA_SMALL = ("experiment=realdata", "simulator.noise_model={noise_json}", "data.n_per_tier=48",
                        "data.n_test_per_tier=16", "data.n_pretrain_pairs=24", "data.n_workers=1",
                        "datamodule.batch_size=16", "trainer.limit_train_batches=2",
                        "trainer.enable_progress_bar=false", "stage=pretrain", "stage.protocol.pretrain.max_epochs=1")
BASE: dict[str, tuple[str, ...]] = {
    "figure peak": (),
    "figure sensitivity": ("sensitivity.n_masses=8", "sensitivity.n_inv_fa=8"),
    "figure waterfall": (),
    "figure snr": (),
    "build-data": (*SMOKE_SMALL, "data.which=high"),
    "evaluate": (*SMOKE_SMALL, *EVALUATE_SMALL, "ckpt={ckpt}"),
    "predict": ("experiment=smoke", "ckpt={ckpt}", "input={good_h5}", "output={tmp}/scores/out.csv"),
    "realdata": ("output={tmp}/real", "realdata.n_sim=200", "realdata.limits.enabled=false"),
    "train": TRAIN_SMALL,
    "train realdata": TRAIN_REALDATA_SMALL,     # python train.py experiment=realdata ... (simulator=realgrid)
    "realdata-train": ("paths.output_dir={tmp}/out", *TRAIN_REALDATA_SMALL[2:]),
    "ablation": (*SMALL_DATA_ABLATION, "sweep_dir={sweep}"),
}


@dataclass(frozen=True)
class Case:
    """One bad command line and what its one-line error must name."""

    command: str                 # key of BASE: "figure peak", "build-data", "train", ...
    overrides: tuple[str, ...]   # added after BASE[command]
    field: str                   # must appear in the one stderr line
    klass: int                   # issue-11 class (2, 3 or 4)
    exit_codes: frozenset[int] = field(default_factory=lambda: frozenset({2}))
    note: str = ""
    absent: str = ""             # must NOT appear on stderr (e.g. a system file's content)
    timeout_s: int = 300         # the runner's alarm: a read that blocks (a FIFO) fails the row instead of hanging
    rlimit_room_mib: int = 0     # > 0: run under RLIMIT_AS = the current size + this much

    @property
    def id(self) -> str:
        text = " ".join(self.overrides) or "(no overrides)"
        round_two = f"hostile{self.klass - 100} " if self.klass > 100 else ""   # -k hostile: the second round
        return f"{round_two}{self.command}: {text}"[:110]


# --------------------------------------------------------------------------------------- generated
#: (command, field, kind, class): every value of BAD_VALUES[kind] is one case naming ``field``.
FIELD_ROWS: tuple[tuple[str, str, str, int], ...] = (
    # physics (figure peak: builds PhysicsSettings first)
    ("figure peak", "physics.convention", "choice", 4),
    ("figure peak", "physics.shape", "choice", 4),
    ("figure peak", "physics.channel_response", "choice", 4),
    ("figure peak", "physics.rho_gev_cm3", "pos_float", 4),
    ("figure peak", "physics.distance_m", "pos_float", 4),
    ("figure peak", "physics.ref_freq_hz", "pos_float", 4),
    # sensitivity study
    ("figure sensitivity", "sensitivity.m_a_min_ev", "pos_float", 4),
    ("figure sensitivity", "sensitivity.inv_fa_max_gev", "pos_float", 4),
    ("figure sensitivity", "sensitivity.n_masses", "pos_int", 4),
    ("figure sensitivity", "sensitivity.chunk_channels", "pos_int", 4),
    ("figure sensitivity", "sensitivity.alignment", "choice", 4),
    ("figure sensitivity", "sensitivity.method", "choice", 4),
    # simulation settings (waterfall and SNR figures)
    ("figure waterfall", "observation.t_obs_s", "pos_float", 4),
    ("figure waterfall", "observation.channels_per_tile", "pos_int", 4),
    ("figure waterfall", "pulsar.period_s", "pos_float", 4),
    ("figure waterfall", "pulsar.duty_cycle", "fraction", 4),
    ("figure snr", "pulsar.dm_pc_cm3", "nonneg_float", 4),
    ("figure snr", "noise.n_harmonics", "pos_int", 4),
    ("figure snr", "noise.red_noise", "bool", 4),
    # curve sets
    ("build-data", "data.n_per_tier", "pos_int", 4),
    ("build-data", "data.val_fraction", "fraction", 4),
    ("build-data", "data.edge_margin_channels", "nonneg_float", 4),
    ("build-data", "data.snr_definition", "choice", 4),
    ("build-data", "data.which", "choice", 4),
    ("build-data", "data.n_workers", "nonneg_int", 4),
    ("build-data", "seed", "nonneg_int", 4),
    ("build-data", "observation.epochs_per_block", "pos_int", 4),
    # evaluation settings: all read after the test set is built and scored, unless checked first
    ("evaluate", "evaluate.threshold", "fraction", 3),
    ("evaluate", "evaluate.optimal.offsets_per_channel", "pos_int", 3),
    ("evaluate", "evaluate.optimal.threshold", "finite_float", 3),
    ("evaluate", "evaluate.peak_search.target_fpr", "fraction", 3),
    ("evaluate", "evaluate.efficiency.snr_step", "pos_float", 3),
    ("evaluate", "evaluate.efficiency.n_null", "pos_int", 3),
    ("evaluate", "evaluate.negative_control.extra_noise_sigma", "nonneg_float", 3),
    ("evaluate", "evaluate.ensemble.min_positive_fraction", "fraction", 3),
    ("evaluate", "evaluate.ensemble.n_epochs", "pos_int", 3),
    ("evaluate", "evaluate.seed", "nonneg_int", 3),
    # prediction
    ("predict", "evaluate.predict.threshold", "fraction", 4),
    # real data: grid, detector and limit settings
    ("realdata", "realdata.grid.channel_width_hz", "pos_float", 4),
    ("realdata", "realdata.grid.n_chan", "pos_int", 4),
    ("realdata", "realdata.grid.min_coverage", "fraction", 4),
    ("realdata", "realdata.target_fpr", "fraction", 3),
    ("realdata", "realdata.n_sim", "pos_int", 3),
    ("realdata", "realdata.limits.efficiency", "fraction", 3),
    # ablation: the optimal detector's settings are used after the test set is built and scored
    ("ablation", "evaluate.optimal.offsets_per_channel", "pos_int", 3),
    # training: trainer settings are used only after every curve set is built
    ("train", "trainer.torch_threads", "pos_int", 3),
    ("train", "stage.protocol.pretrain.lr", "pos_float", 4),
    ("train", "stage.protocol.pretrain.max_epochs", "pos_int", 4),
    ("train", "datamodule.batch_size", "pos_int", 3),
)


def _null_ok(kind: str, value: str, row_field: str) -> bool:
    """``null`` is a documented value for a few settings (one thread per core, all cores)."""
    return value == "null" and row_field in {"trainer.torch_threads", "data.n_workers"}


def generated_cases() -> list[Case]:
    out = []
    for command, row_field, kind, klass in FIELD_ROWS:
        for value in BAD_VALUES[kind]:
            if _null_ok(kind, value, row_field):
                continue
            out.append(Case(command, (f"{row_field}={value}",), row_field, klass))
    return out


# --------------------------------------------------------------------------------------- explicit
#: Rows that need a file, a structure or a combination (still one row each, no code).
SPECIAL_CASES: tuple[Case, ...] = (
    # the dispatcher
    Case("", ("no-such-command",), "axionml", 2),
    Case("", ("figure", "nope"), "axionml figure", 2),
    # class 1: a checkpoint that names a callable must not run it (it would create a file)
    Case("predict", ("ckpt={crafted_ckpt}",), "ckpt", 1, note="crafted checkpoint"),
    Case("evaluate", ("ckpt={crafted_ckpt}",), "ckpt", 1, note="crafted checkpoint"),
    # class 2: files, folders, the environment
    Case("build-data", ("paths.data_dir={file}/data",), "paths.data_dir", 2, note="under a regular file"),
    Case("figure peak", ("paths.figures_dir={file}/figs",), "paths.figures_dir", 2),
    Case("predict", ("output={tmp}/scores",), "output", 2, note="a path without .csv"),
    Case("predict", ("output={dir_csv}",), "output", 2, note="an existing folder named .csv"),
    Case("predict", ("output={file}/scores.csv",), "output", 2, note="under a regular file (unwritable)"),
    Case("predict", ("output=/proc/axionml-scores.csv",), "output", 2, note="an unwritable place"),
    Case("predict", ("input={huge_h5}",), "x", 2, note="an HDF5 that declares a huge x"),
    Case("predict", ("input={nan_h5}",), "x", 2),
    Case("predict", ("input={not_h5}",), "input", 2),
    Case("predict", ("input={dir}",), "input", 2, note="a folder"),
    Case("predict", ("input={empty_x_h5}",), "x", 2, note="zero curves"),
    Case("predict", ("input={wrong_grid_h5}",), "freqs_hz", 2),
    Case("predict", ("input={unsorted_h5}",), "freqs_hz", 2),
    Case("predict", ("ckpt={garbage_ckpt}",), "ckpt", 2),
    Case("predict", ("ckpt={missing}/final.ckpt",), "ckpt", 2),
    Case("predict", ("ckpt={dir}",), "ckpt", 2),
    Case("predict", ("ckpt=null",), "ckpt", 2),
    Case("predict", ("input=null",), "input", 2),
    Case("evaluate", ("ckpt={missing}/final.ckpt",), "ckpt", 2, note="a final.ckpt that is not there"),
    Case("evaluate", ("ckpt={garbage_ckpt}",), "ckpt", 2),
    Case("evaluate", ("ckpt={truncated_ckpt}",), "ckpt", 2, note="a checkpoint cut short"),
    Case("evaluate", ("ckpt={foreign_ckpt}",), "ckpt", 2, note="a torch file that is not an axionml checkpoint"),
    Case("evaluate", ("paths.output_dir={file}/out",), "paths.output_dir", 2),
    Case("evaluate", ("paths.data_dir={file}/data",), "paths.data_dir", 2),
    Case("realdata", ("realdata.grid.bogus_key=1",), "realdata.grid.bogus_key", 2, note="an unknown key"),
    Case("realdata", ("+realdata.grid.bogus_key=1",), "realdata.grid", 2, note="an unknown key"),
    Case("realdata", ("par={missing}/x.par", "tim={b1855_tim}"), "par", 2),
    Case("realdata", ("par={empty_file}", "tim={b1855_tim}"), "par", 2),
    Case("realdata", ("par={binary_file}", "tim={b1855_tim}"), "par", 2),
    Case("realdata", ("par={b1855_par}", "tim={truncated_tim}"), "tim", 2),
    Case("realdata", ("par={b1855_par}", "tim={dir}"), "tim", 2),
    Case("realdata", ("tim={b1855_tim}",), "par", 2, note="a tim without its par"),
    Case("realdata", ("output={tmp}/real/real.h5",), "output", 2, note="a file name where a folder is wanted"),
    Case("realdata", ("output={file}/real",), "output", 2, note="under a regular file"),
    Case("realdata", ("ckpt={garbage_ckpt}",), "ckpt", 3, note="a bad checkpoint, read after the analysis"),
    Case("realdata", ("ckpt={ckpt}",), "ckpt", 3, note="a model on another grid, found after the analysis"),
    Case("train realdata", ("simulator.noise_model={missing}/x.noise.json",), "simulator.noise_model", 2,
         note="the noise-model file `axionml realdata` writes is not there"),
    Case("train realdata", ("simulator.noise_model={garbled_noise_json}",), "simulator.noise_model", 2,
         note="a noise-model file cut short"),
    Case("train realdata", ("simulator.noise_model={noise_json_bad_format}",), "format", 2),
    Case("train realdata", ("simulator.noise_model={noise_json_bad_sigma}",), "sigma_s", 2),
    Case("train realdata", ("simulator.noise_model={noise_json_bad_term}",), "nuisance_terms", 2,
         note="a name read from the file is only ever compared, never imported"),
    Case("train realdata", ("simulator.noise_model={noise_json_other_grid}",), "observation", 2,
         note="a noise model of another grid than the experiment's"),
    Case("train realdata", ("model.in_channels=1",), "model.in_channels", 3,
         note="masked curves need the mask channel; refused before any set is built"),
    Case("train realdata", ("model.in_channels=3",), "model.in_channels", 4),
    Case("realdata-train", ("par={missing}/x.par", "tim={b1855_tim}"), "par", 2),
    Case("realdata-train", ("par={b1855_par}", "tim={truncated_tim}"), "tim", 2),
    Case("realdata-train", ("trainer.accelerator=tpu",), "trainer.accelerator", 3, note="checked before the fit"),
    Case("realdata-train", ("realdata.grid.flag_value=nope",), "realdata.grid.flag_value", 4),
    Case("train", ("model=no_such_model",), "model", 2, note="Hydra: missing config group option"),
    Case("train", ("no_such_key=1",), "no_such_key", 2, note="Hydra: unknown key"),
    Case("train", ("model.dropout=0.3,0.5",), "model.dropout", 2, note="Hydra: a sweep without -m"),
    Case("train", ("physics.rho_gev_cm3=[1",), "overrides", 2, note="Hydra: override grammar"),
    Case("train", ("trainer.no_such_arg=1",), "trainer", 2),
    Case("train", ("+trainer.no_such_arg=1",), "trainer", 2),
    Case("train", ("stage=no_such_stage",), "stage", 2),
    Case("train", ("ckpt_path={missing}/final.ckpt",), "ckpt_path", 2),
    Case("train", ("ckpt_path={garbage_ckpt}",), "ckpt_path", 2),
    Case("train", ("init_ckpt={missing}/final.ckpt",), "init_ckpt", 2),
    Case("train", ("init_ckpt={ckpt}",), "init_ckpt", 2, note="a checkpoint on another grid"),
    Case("train", ("paths.data_dir={file}/data",), "paths.data_dir", 2),
    Case("train", ("hydra.run.dir={file}/run",), "hydra.run.dir", 2),
    Case("ablation", ("sweep_dir=null",), "sweep_dir", 2),
    Case("ablation", ("sweep_dir={missing}",), "sweep_dir", 2),
    Case("ablation", ("sweep_dir={dir}",), "sweep_dir", 2, note="a folder without runs"),
    Case("ablation", ("sweep_dir={file}",), "sweep_dir", 2, note="a regular file"),
    Case("ablation", ("sweep_dir={sweep_garbage}",), "ckpt", 2, note="a variant's final.ckpt is not a checkpoint"),
    Case("ablation", ("paths.data_dir={file}/data",), "paths.data_dir", 2),
    # class 3: checks after work
    Case("ablation", ("sweep_dir={sweep_no_json}",), "curriculum.json", 3, note="read after the scoring"),
    Case("ablation", ("observation.channels_per_tile=4",), "observation", 3,
         note="variants on another grid, found after the test set was built"),
    Case("train", ("trainer.accelerator=tpu",), "trainer.accelerator", 3),
    Case("train", ("trainer.precision=bogus",), "trainer.precision", 3),
    Case("train", ("trainer.devices=0",), "trainer.devices", 3),
    Case("train", ("callbacks.model_checkpoint.mode=sideways",), "callbacks.model_checkpoint", 3),
    Case("train", ("+logger.no_such_argument=1",), "logger", 3),
    Case("train", ("stage.run=[pretrain,bogus]",), "stage.run", 3),
    Case("train", ("model.dropout=2",), "model.dropout", 3),
    Case("train", ("model.n_filters=0",), "model.n_filters", 3),
    Case("evaluate", ("evaluate.efficiency.fprs=[2]",), "evaluate.efficiency.fprs", 3),
    Case("evaluate", ("evaluate.efficiency.fprs=[]",), "evaluate.efficiency.fprs", 3),
    Case("evaluate", ("evaluate.efficiency.definitions=[bogus]",), "evaluate.efficiency.definitions", 3),
    Case("evaluate", ("evaluate.efficiency.snr_min=9",), "evaluate.efficiency.snr_max", 3),
    Case("evaluate", ("evaluate.efficiency.snr_step=-0.5",), "evaluate.efficiency.snr_step", 3),
    Case("evaluate", ("evaluate.negative_control.ambiguous_band=[0.8,0.2]",),
         "evaluate.negative_control.ambiguous_band", 3),
    Case("evaluate", ("evaluate.negative_control.n_curves=0",), "evaluate.negative_control.n_curves", 3),
    Case("evaluate", ("evaluate.ensemble.target_false_alarm=2",), "evaluate.ensemble.target_false_alarm", 3),
    Case("evaluate", ("evaluate.ensemble.signal_snr=-1",), "evaluate.ensemble.signal_snr", 3),
    Case("evaluate", ("evaluate.output_subdir=../../escape",), "evaluate.output_subdir", 3),
    Case("evaluate", ("evaluate.bound_only=maybe",), "evaluate.bound_only", 3),
    Case("realdata", ("realdata.prior_snr=[8,3]",), "realdata.prior_snr", 3),
    Case("realdata", ("realdata.seed=abc",), "realdata.seed", 3),
    # class 4: the message must name the right thing
    Case("build-data", ("data=null",), "data", 4),
    Case("build-data", ("data.tiers.high=[10,8]",), "data.tiers.high", 4),
    Case("build-data", ("data.tiers=null",), "data.tiers", 4),
    Case("build-data", ("observation.band_high_hz=5e8",), "observation.band_high_hz", 4),
    Case("figure sensitivity", ("physics.channel_response=average",), "physics.channel_response", 4,
         note="the abs shape has no channel mean at a resonance inside a channel"),
    Case("realdata", ("realdata.grid.flag_value=nope",), "realdata.grid.flag_value", 4),
    Case("predict", ("input={huge_values_h5}",), "x", 4, note="huge x values are the file's, not the checkpoint's"),
    Case("predict", ("input={duplicate_freqs_h5}",), "freqs_hz", 4, note="duplicated channel centres"),
)


def all_cases() -> list[Case]:
    """Every row: the generated field cases, the explicit ones, then the second round's (``fault_cases_hostile``)."""
    from fault_cases_hostile import HOSTILE_CASES

    return generated_cases() + list(SPECIAL_CASES) + list(HOSTILE_CASES)
