"""The table's second round: a full disk, hostile tim/HDF5 inputs, declared sizes, nonsense timing input.

``klass`` is ``100 + n`` for class ``n`` of this round (:data:`CLASSES`).  Every row runs under the
runner's alarm (:attr:`Case.timeout_s`: a FIFO or ``/dev/zero`` that is read would otherwise hang or
fill the memory), and ``{full}`` is a full 64 KiB tmpfs (skipped, with the reason, where ``mount`` is
not permitted).  The same promise as the first round: one stderr line naming the field or file, exit 2,
nothing new or changed on disk; :attr:`Case.absent` must not appear in the line (a system file's content).
"""

from __future__ import annotations

from fault_cases import Case

#: ``klass - 100`` -> what the class probes.
CLASSES = {1: "a full disk during a write", 2: "hostile text inputs (INCLUDE, devices, FIFOs, BOM)",
           3: "HDF5 indirection (links, virtual datasets, external storage)", 4: "output names that collide",
           5: "declared sizes (budgets)", 6: "nonsense timing input", 9: "tracebacks / the field not named",
           10: "outputs that fail only after the work", 11: "garbage accepted silently"}

B1855 = ("par={b1855_par}",)
SHORT = ("par={b1855_par}", "tim={short_tim}")


def _tim(value: str, field: str = "tim", **kw) -> Case:
    return Case("realdata", (*B1855, f"tim={value}"), field, 102, **kw)


def _par(value: str, klass: int = 106, field: str = "par", **kw) -> Case:
    return Case("realdata", (f"par={value}", "tim={short_tim}"), field, klass, **kw)


HOSTILE_CASES: tuple[Case, ...] = (
    # 1. a full disk: one line naming the file, exit 2, nothing under the final name
    Case("build-data", ("paths.data_dir={full}/data",), "full/data/curves/", 101, note="HDF5 write"),
    Case("figure peak", ("paths.figures_dir={full}/figs",), "full/figs/peak.png", 101, note="PNG write"),
    Case("predict", ("output={full}/scores.csv",), "full/scores.csv", 101, note="CSV write"),
    Case("realdata", ("output={full}/real", "par={b1855_par}", "tim={b1855_tim}"), "full/real/", 101,
         note="the staged outputs; the staging folder is removed"),
    Case("train", ("hydra.run.dir={full}/run",), "full/run/.hydra/", 101, note="Hydra's config files"),
    Case("evaluate", ("paths.data_dir={full}/data", "paths.output_dir={full}/out"), "full/data/curves/", 101,
         note="the test set's write (its outputs' writes: the predict and figure rows)"),
    # 2. text inputs: regular files only, bounded, INCLUDE followed with the same rules
    _tim("{inc_zero_tim}", note="INCLUDE /dev/zero"),
    _tim("{inc_fifo_tim}", note="INCLUDE of a FIFO"),
    _tim("{inc_system_tim}", absent="root:", note="INCLUDE /etc/passwd: its content is not quoted"),
    _tim("{inc_missing_tim}", "tim: no such file", note="INCLUDE of a missing file"),
    _tim("{inc_cycle_tim}", "(a cycle)", note="a tim that INCLUDEs itself"),
    _tim("{inc_folder_tim}", "is a folder", note="INCLUDE of a folder"),
    _tim("{bom_tim}", "byte-order mark", note="a UTF-8 byte-order mark"),
    _tim("{utf16_tim}", "UTF-16"),
    _tim("{fifo}", note="the tim itself a FIFO"),
    _tim("/dev/zero"),
    _tim("/dev/full"),
    Case("realdata", ("par={bom_par}", "tim={short_tim}"), "par: bom.par starts with a UTF-8 byte-order mark", 102,
         note="a BOM-prefixed par"),
    Case("realdata", ("par={fifo}", "tim={short_tim}"), "par", 102),
    Case("realdata", ("par=/dev/zero", "tim={short_tim}"), "par", 102),
    Case("realdata-train", (*B1855, "tim={inc_zero_tim}"), "tim", 102),
    Case("realdata-train", (*B1855, "tim={fifo}"), "tim", 102),
    # 3. HDF5 inputs: a plain internal dataset or one line
    Case("predict", ("input={h5_external_link}",), "x", 103, note="an ExternalLink to another file"),
    Case("predict", ("input={h5_link_to_fifo}",), "x", 103, note="an ExternalLink to a FIFO: not followed"),
    Case("predict", ("input={h5_soft_cycle}",), "x", 103, note="a soft-link cycle"),
    Case("predict", ("input={h5_virtual}",), "x", 103, note="a virtual dataset of another file"),
    Case("predict", ("input={h5_virtual_missing}",), "x", 103, note="a virtual dataset whose source is gone"),
    Case("predict", ("input={h5_external_storage}",), "x", 103, absent="root:",
         note="external raw storage in /etc/passwd"),
    Case("predict", ("input={fifo_h5}",), "input", 103, note="a FIFO named .h5"),
    Case("predict", ("input=/dev/zero",), "input", 103),
    Case("predict", ("input={h5_wide}",), "x: declares shape", 103, note="x declares more columns than freqs_hz has"),
    # 4. outputs that would overwrite each other
    Case("realdata", ("par={same_names}",), "par", 104, note="PSR J1/2 and PSR J1_2 in one folder"),
    # 5. declared sizes: refused by the setting's name before the allocation
    Case("build-data", ("data.n_per_tier=100000000",), "data.n_per_tier", 105),
    Case("build-data", ("data.which=pretrain", "data.n_pretrain_pairs=100000000"), "data.n_pretrain_pairs", 105),
    Case("train", ("data.n_pretrain_pairs=100000000",), "data.n_pretrain_pairs", 105),
    Case("realdata", ("realdata.n_sim=100000000",), "realdata.n_sim", 105),
    Case("realdata", ("realdata.grid.flag_value=L-wide_PUPPI", "realdata.grid.n_chan=100000000"),
         "realdata.grid.n_chan",
         105, note="a fixed grid (flag_value=auto derives n_chan from the TOAs)"),
    Case("realdata", (*B1855, "tim={huge_tim}"), "tim", 105, note="a 65 MiB tim (sparse): over the size cap"),
    Case("predict", ("input={h5_gzip_declared}",), "x", 105, rlimit_room_mib=2048,
         note="a small gzip file declaring 9.3 GiB, under an address-space limit (RLIMIT_AS)"),
    Case("predict", ("ckpt={inflating_ckpt}",), "ckpt", 105, note="a member deflated 1000:1"),
    Case("evaluate", ("ckpt={inflating_ckpt}",), "ckpt", 105),
    Case("predict", ("ckpt={wide_lstm_ckpt}",), "ckpt", 105, note="lstm_hidden=6000 in the file, not allocated"),
    Case("evaluate", ("ckpt={wide_lstm_ckpt}",), "ckpt", 105),
    # 6. timing input PINT accepts but no pulsar has
    _par("{f0_huge_par}", note="F0 = 1e10 Hz"),
    _par("{f0_tiny_par}", note="F0 = 1e-6 Hz"),
    _par("{unknown_keys_par}", note="100000 keys PINT does not know"),
    Case("realdata", (*B1855, "tim={tiny_error_tim}"), "tim", 106, note="a TOA error of 1e-30 us"),
    Case("realdata", (*B1855, "tim={huge_error_tim}"), "tim", 106, note="a TOA error of 1e9 us"),
    Case("realdata", (*B1855, "tim={efac_huge_tim}"), "tim", 106, note="tim EFAC 1e30"),
    Case("realdata", (*B1855, "tim={efac_tiny_tim}"), "tim", 106, note="tim EFAC 1e-30"),
    Case("realdata", (*B1855, "tim={freq_huge_tim}"), "tim", 106, note="a TOA at 1e30 Hz"),
    Case("realdata", (*B1855, "tim={mjd_negative_tim}"), "tim", 106, note="a TOA at MJD -100"),
    Case("realdata", (*B1855, "tim={mjd_future_tim}"), "tim", 106, note="a TOA at MJD 416794"),
    Case("realdata", (*B1855, "tim={inc_emax_tim}"), "tim", 106, note="TOAs PINT drops in an INCLUDEd part (EMAX)"),
    Case("realdata-train", (*B1855, "tim={efac_huge_tim}"), "tim", 106,
         note="refused before a noise.json train.py would refuse is written"),
    Case("realdata-train", ("par={f0_huge_par}", "tim={short_tim}"), "par", 106),
    # 9. tracebacks and messages that did not name the field or the file
    Case("train", ("hydra.job_logging.handlers.file.class=nope.Nope",), "hydra.job_logging", 109),
    Case("", ("--config-dir", "{broken_conf}", "figure", "peak", "experiment=broken"), "broken.yaml", 109,
         note="a broken YAML in --config-dir"),
    Case("ablation", ("sweep_dir={sweep_run_empty}",), "curriculum.json", 109, note='"run": []'),
    Case("ablation", ("sweep_dir={sweep_deep}",), "curriculum.json", 109, note="nested 100000 deep"),
    Case("figure peak", ("physics.rho_gev_cm3=5e-324",), "physics.rho_gev_cm3", 109),
    Case("figure peak", ('physics.rho_gev_cm3=${oc.decode:"[1"}',), "physics", 109,
         note="a resolver error inside a node blamed 'config'"),
    Case("train realdata", ("simulator.noise_model={noise_json_deep}",), "simulator.noise_model", 109,
         note="a noise.json nested 100000 deep"),
    Case("realdata", ("output=/dev/full",), "output", 109, note="a character device, not 'a regular file'"),
    Case("build-data", ("paths.data_dir=/dev/full",), "paths.data_dir", 109),
    # 10. outputs that used to fail only after the work
    Case("predict", ("output={loop}/scores.csv",), "output", 110, note="under a symbolic-link loop"),
    Case("realdata", ("output={loop}/real",), "output", 110),
    Case("figure peak", ("paths.figures_dir={loop}/figs",), "paths.figures_dir", 110),
    Case("predict", ("output={tmp}/{long_name}.csv",), "output", 110, note="a name over NAME_MAX"),
    # 11. garbage that was accepted silently
    Case("ablation", ("sweep_dir={sweep_run_string}",), "curriculum.json: run", 111, note='"run": "extremely_low"'),
    Case("ablation", ("sweep_dir={sweep_label_inf}",), "label_fraction", 111),
    Case("ablation", ("sweep_dir={sweep_label_negative}",), "label_fraction", 111),
    Case("figure peak", ("physics.rho_gev_cm3=1e308",), "physics.rho_gev_cm3", 111, note="a NaN figure"),
    Case("train", ("+trainer.max_epochs=-1",), "trainer.max_epochs", 111),
    Case("figure peak", ("+hydra.callbacks.x._target_=builtins.print",), "hydra.callbacks", 111),
    Case("figure waterfall", ("hydra.verbose=true",), "hydra.verbose", 111),
    _par("{esc_name_par}", klass=111, field="PSR name holds", absent="\x1b", note="ESC sequences in the PSR name"),
    Case("realdata", (*B1855, "tim={esc_flag_tim}"), "a flag holds control characters", 111, absent="\x1b",
         note="an ESC sequence in a backend flag"),
)
