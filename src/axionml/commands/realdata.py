"""``axionml realdata [par=FILE tim=FILE | par=FOLDER] [ckpt=MODEL] [output=FOLDER]``.

Real TOAs to a verdict and a limit (:mod:`axionml.realdata`): every par/tim pair is read and checked
first (any bad file: one line, exit 2, nothing written); then, per pulsar and backend, the TOAs are
cut into masked epochs on the ``realdata.grid`` (``realdata.grid.flag_value=auto``: every backend on
its own automatic grid, :mod:`axionml.realdata.grids`), a noise model is fitted to them, the real
epochs are whitened and scored by the peak search, the optimal detector and (with ``ckpt=``) the
network, each at a threshold set on simulated nulls of the fitted model for ``realdata.target_fpr``,
and the 95% limits on 1/f_a are computed in both conventions.  Written into ``output`` (default
``<paths.data_dir>/real``), per pulsar ``<PSR>_<backend>.{h5,scores.csv,limits.csv,summary.json,curves.png}``;
with several pulsars or backends also ``combined.limits.csv`` and ``combined.summary.json`` (the
persistent amplitude shared by all pulsars of a backend grid, each scaled by its distance; the pooled
per-epoch verdict); always ``static.limits.csv`` and ``static.summary.json`` — one likelihood for a static
signal per backend grid across its pulsars that pass the whiteness gate (:mod:`axionml.realdata.static`) —
and, with ``realdata.coverage.enabled``, ``coverage.csv`` and ``per_epoch_selection.csv``
(:mod:`axionml.realdata.coverage`).  Pairs are read and analyses run on ``realdata.n_workers`` local processes
(:mod:`axionml.realdata.jobs`; the numbers do not depend on it).  The whole set is written all-or-nothing
(:func:`~axionml.realdata.outputs.staged_outputs`).
"""

from __future__ import annotations

import logging
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from axionml.building import instantiate_checked
from axionml.commands.common import evaluate_settings
from axionml.data.curves import check_same_grid
from axionml.evaluate import report
from axionml.evaluate.metrics import clopper_pearson, threshold_at_fpr
from axionml.evaluate.scoring import check_grid, network_scores, operating_threshold
from axionml.exceptions import AxionMLError, ConfigError, DataFileError
from axionml.io.paths import check_output_dir
from axionml.realdata.backends import analysis_line, backend_table, carried_flags, check_flag_value, check_pair_text
from axionml.realdata.combine import combined_limits, combined_summary, split_by_whiteness, three_masses
from axionml.realdata.distance import add_distance_limits
from axionml.realdata.grids import backend_grids
from axionml.realdata.halo import own_line_of_sight
from axionml.realdata.jobs import Failed, analyse_job, job_seeds, load_pair, run_all
from axionml.realdata.noisedict import enterprise_noise_dict
from axionml.realdata.outputs import output_stem, staged_outputs, write_pulsar
from axionml.realdata.pipeline import NetworkResult, PulsarResult, bank_templates, pulsar_limits
from axionml.realdata.robust import whiteness_gate
from axionml.realdata.settings import RealDataSettings
from axionml.realdata.static import static_limits, static_summary
from axionml.realdata.toas import safe_name

if TYPE_CHECKING:  # pragma: no cover
    from omegaconf import DictConfig

    from axionml.realdata.epochs import EpochGrid
    from axionml.realdata.toas import TimingData

log = logging.getLogger(__name__)


def _load_network(cfg: DictConfig):
    """The ``ckpt`` model, loaded before any TOA is read (a bad checkpoint is refused before the analysis)."""
    from axionml.training.checkpoint import load_model  # deferred: torch + Lightning (~2 s), only with ckpt=

    try:
        return load_model(cfg.get("ckpt"))
    except AxionMLError:
        raise
    except Exception as err:  # any loader failure means "not a usable axionml checkpoint"
        raise DataFileError("ckpt", f"{cfg.ckpt} could not be loaded ({type(err).__name__})",
                            "a checkpoint written by axionml training") from err


def _network(module, result, settings: RealDataSettings, fixed: float | None,
             rng: np.random.Generator) -> NetworkResult:
    """Network scores of the real epochs at the checkpoint's calibrated operating threshold (it is
    set on the validation noise curves of its training sets; ``evaluate.threshold`` overrides it), the
    fraction of real epochs above it beside the fraction of ``realdata.n_sim`` fresh simulated nulls of
    the fitted noise model (the real σ and masks) above it, both with 95% binomial intervals; and, for
    comparison, the threshold set on those nulls for ``realdata.target_fpr``.  A two-channel model gets
    the mask as its second input; a one-channel one sees masked channels as 0."""
    check_grid(module.freqs_hz, result.curves.freqs_hz, "the realdata grid")
    threshold, source = operating_threshold(fixed, module)
    null = result.noise.simulate(result.curves, settings.n_sim, rng)
    null_scores = network_scores(module, null["x"], "simulated nulls: x", mask=null["mask"])
    scores = network_scores(module, np.where(result.curves.mask, result.x, 0.0), "realdata: x",
                            mask=result.curves.mask)
    k_null, n_null = int(np.sum(null_scores > threshold)), int(null_scores.size)
    k, n = int(np.sum(scores > threshold)), int(scores.size)
    own = threshold_at_fpr(null_scores, settings.target_fpr)
    channels = int(getattr(module, "in_channels", 1))
    return NetworkResult(
        scores=scores, threshold=float(threshold), threshold_source=source, positive=k, n_epochs=n,
        positive_fraction=k / n, positive_fraction_95ci=clopper_pearson(k, n), null_fpr=k_null / n_null,
        null_fpr_95ci=clopper_pearson(k_null, n_null), n_null=n_null,
        null_source=f"{n_null} simulated null epochs of the fitted noise model (real masks and sigma)",
        threshold_set_on_these_nulls=own, threshold_set_on_these_nulls_target_fpr=settings.target_fpr,
        positive_fraction_at_that_threshold=float(np.mean(scores > own)),
        input=("whitened x and the 0/1 channel mask (two input channels)" if channels == 2 else
               "whitened x with masked channels set to 0 (one input channel)"))


class Analysed(NamedTuple):
    """One analysed pulsar/backend as the static likelihood and the coverage study take it."""

    result: PulsarResult
    data: TimingData
    grid: EpochGrid


class Scored(NamedTuple):
    """One analysed pulsar/backend with what is written for it: the network's verdict (or None) and its limits."""

    result: PulsarResult
    network: NetworkResult | None
    limits: list[dict[str, object]]


#: Working float64 arrays of one simulated or real epoch on the grid (x, mask, residual, sigma, scores, spare).
_ARRAYS_PER_EPOCH = 6


def check_realdata_budget(job: RealDataSettings, n_toa: int) -> None:
    """Refuse, by setting, a grid or a simulation count whose arrays cannot fit in memory (:mod:`axionml.io.budget`):
    the epochs (at most one per TOA) and the detector bank on ``realdata.grid.n_chan`` channels, and the
    ``realdata.n_sim`` simulated null epochs, before any of them is allocated."""
    from axionml.io.budget import check_budget

    n_chan = int(job.grid.n_chan)
    check_budget("realdata.grid.n_chan", 8.0 * n_chan * max(n_toa * 3, n_chan * job.bank_offsets_per_channel),
                 f"a grid of {n_chan} channels (binned epochs and the detector bank)")
    check_budget("realdata.n_sim", 8.0 * _ARRAYS_PER_EPOCH * job.n_sim * n_chan,
                 f"{job.n_sim} simulated null epochs of {n_chan} channels")


def check_distinct_stems(folder: Path, names: list[tuple[str, str]]) -> None:
    """Refuse pulsar/backend names that sanitise to one output name (``PSR J1/2`` and ``J1_2``), which
    would overwrite each other's files, before any analysis."""
    from axionml.realdata.outputs import output_stem

    seen: dict[str, tuple[str, str]] = {}
    for psr, backend in names:
        stem = output_stem(folder, psr, backend).name
        if stem in seen and seen[stem] != (psr, backend):
            raise DataFileError("par", f"the pulsars {seen[stem][0]!r} and {psr!r} would both write {stem}.*",
                                "pulsar names (PSR) that stay distinct as file names, or separate output folders")
        seen[stem] = (psr, backend)


def _coverage(settings: RealDataSettings, physics, static, analysed, results):
    """``realdata.coverage.enabled``: the end-to-end injections of :mod:`axionml.realdata.coverage` — static
    signals per backend grid (physical convention) and signals at the per-epoch limit, static and in every other
    epoch, per analysis."""
    if not (settings.coverage.enabled and static):
        return [], []
    from axionml.realdata.coverage import coverage_study, per_epoch_selection

    rng = np.random.default_rng([settings.seed, 4])
    points, selection = [], []
    for s in static:
        if s.convention != "physical":
            continue
        group = [a for a in analysed if a[0].flag_value == s.backend.rstrip("'")
                 and {p.psr for p in s.pulsars} >= {a[0].psr}]
        points += coverage_study(group, s, physics, settings, rng)
    limits_of = {id(r): rows for r, _, rows in results}
    for result, data, grid in analysed:
        for every in (1, 2):
            selection += per_epoch_selection(result, data, grid, limits_of.get(id(result), []), physics, settings, rng,
                                             max(2, settings.coverage.n_realisations // 10), every)
    return points, selection


def run(cfg: DictConfig) -> list[Path]:
    """Analyse every par/tim pair of ``cfg.realdata`` and write the outputs listed in the module docstring."""
    settings = instantiate_checked(cfg.realdata, "realdata", RealDataSettings, _convert_="all")
    evaluate = evaluate_settings(cfg)
    physics = instantiate_checked(cfg.physics, "physics")
    folder = Path(str(cfg.get("output") or Path(str(cfg.paths.data_dir)) / "real"))
    if folder.suffix:
        raise ConfigError("output", f"got {str(folder)!r}", "a folder (the files are named after each pulsar)")
    folder = check_output_dir("output" if cfg.get("output") else "paths.data_dir", folder)   # `..` resolved
    pairs = settings.pairs()
    check_flag_value(pairs, settings.grid.flag, settings.grid.flag_value)   # on the tim text, before PINT
    for pair in pairs:              # missing, binary, wideband files: refused in seconds, not after PINT's reads
        try:
            check_pair_text(*pair)
        except DataFileError:
            if len(pairs) == 1 or not settings.skip_bad_pairs:
                raise
    module = _load_network(cfg) if cfg.get("ckpt") else None    # before any TOA is read
    datasets, skipped = [], []
    for (par, tim), data in zip(pairs, run_all(load_pair, pairs, settings.n_workers)):   # all checked first
        if isinstance(data, Failed):
            if len(pairs) == 1 or not settings.skip_bad_pairs:
                raise data.error
            skipped.append({"par": str(par), "tim": str(tim), "reason": str(data.error)})
            log.warning("%s: skipped (%s)", par.name, data.error)
        else:
            datasets.append(data)
    if not datasets:
        raise DataFileError("par", f"no readable par/tim pair in {settings.par}", "a folder with usable pairs")
    grids, no_grid = backend_grids(datasets, settings.grid)
    skipped += no_grid
    log.info("backends (realdata.grid.flag=%s):\n%s", settings.grid.flag,
             backend_table(datasets, grids, no_grid, settings.grid.flag))
    jobs = [(data, replace(settings, grid=grid)) for data in datasets for value, grid in grids.items()
            if value in set(data.flag_values(settings.grid.flag).tolist())]
    if not jobs and len(datasets) == 1 and len(grids) == 1:
        jobs = [(datasets[0], settings)]        # analyse() raises the one clear line (no TOA on this backend)
    for data in datasets:
        if not any(d is data for d, _ in jobs):
            skipped.append({"psr": data.psr, "par": str(data.par), "reason": f"no TOA on the backends "
                            f"{', '.join(grids) or '(none with a usable grid)'}"})
    if module is not None and len(jobs) == 1:   # one grid: a model trained on another is refused before the analysis
        check_same_grid("ckpt", module.freqs_hz, jobs[0][1].grid.freqs_hz, error=DataFileError,
                        allowed="a model trained on the realdata.grid channels")
    _ = [check_realdata_budget(job, int(data.mjd.size)) for data, job in jobs]   # before any array is made
    check_distinct_stems(folder, [(data.psr, job.grid.flag_value) for data, job in jobs])


    if module is not None and jobs:     # a model scores the backends of its own grid; none: refused before the analysis
        def fits(job) -> bool:
            try:
                check_same_grid("ckpt", module.freqs_hz, job.grid.freqs_hz, error=DataFileError)
            except ConfigError:
                return False
            return True

        ok = [fits(j) for _, j in jobs]
        matching = [job for job, good in zip(jobs, ok) if good]
        if not matching:
            check_same_grid("ckpt", module.freqs_hz, jobs[0][1].grid.freqs_hz, error=DataFileError,
                            allowed="a model trained on the realdata.grid channels of one backend (the hand-set grid: "
                                    "realdata.grid.flag_value=<backend>)")
        skipped += [{"psr": d.psr, "backend": j.grid.flag_value, "par": str(d.par),
                     "reason": "the checkpoint was trained on another channel grid"}
                    for (d, j), good in zip(jobs, ok) if not good]
        jobs = matching
    seeds = job_seeds(settings.seed, len(jobs))     # per-job streams: the same numbers on any n_workers
    done = run_all(analyse_job, [(data, job, own_line_of_sight(physics, data), seed,
                                  module is None and job.limits.enabled)
                                 for (data, job), seed in zip(jobs, seeds)], settings.n_workers)
    results, analysed = [], []
    for (data, job), outcome in zip(jobs, done):
        if isinstance(outcome, Failed):
            if len(jobs) == 1:
                err = outcome.error
                raise type(err)(err.field, f"{err.problem} (TOA flags {carried_flags(data.flags)}"
                                + "".join(f"; skipped {s.get('backend', '')}: {s['reason']}" for s in skipped)
                                + ")", err.allowed) from err
            skipped.append({"psr": data.psr, "backend": job.grid.flag_value, "par": str(data.par),
                            "reason": str(outcome.error)})
            log.warning("%s %s: skipped (%s)", data.psr, job.grid.flag_value, outcome.error)
            continue
        result, limits, rng = outcome
        network = None
        if module is not None:
            try:
                network = _network(module, result, job, evaluate.threshold, rng)
            except ConfigError as err:           # a checkpoint trained for another grid
                if len(jobs) == 1:
                    raise
                result.summary["network"] = f"not scored: {err}"
        score_fn = None
        if network is not None:
            score_fn = (lambda sim, m=module: network_scores(m, sim["x"], mask=sim["mask"]), network.threshold)
        if limits is None:                  # with a network (scored here) or without limits
            limits = pulsar_limits(result, job, physics, rng, score_fn) if job.limits.enabled else []
        add_distance_limits(limits, result.distance)     # uniform prior, fixed and marginalised distance
        result.summary["limits_at_three_masses"] = three_masses(limits, job.limits.report_positions)
        results.append(Scored(result, network, limits))
        analysed.append(Analysed(result, data, job.grid))
        log.info("%s", analysis_line(result, limits))
        if network is not None:
            low, high = network.positive_fraction_95ci
            nlow, nhigh = network.null_fpr_95ci
            log.info("network at its calibrated threshold %.4g: %d/%d real epochs positive (%.1f%% [%.1f, %.1f]) vs "
                     "%.1f%% [%.1f, %.1f] of %d simulated nulls", network.threshold, network.positive,
                     network.n_epochs, 100 * network.positive_fraction, 100 * low, 100 * high,
                     100 * network.null_fpr, 100 * nlow, 100 * nhigh, network.n_null)
    if not results:
        reasons = "; ".join(f"{' '.join(str(s[k]) for k in ('psr', 'backend') if k in s) or s.get('par', '')}: "
                            f"{s['reason']}" for s in skipped)
        flags = carried_flags([f for data in datasets for f in data.flags])
        raise DataFileError("par", f"no pulsar has usable epochs on backend {settings.grid.flag_value!r} (TOA flags "
                            f"{flags}; {reasons or 'no backend'})", "narrowband per-channel TOAs (several channels per "
                            "epoch) on a backend with a usable grid; realdata.grid.flag_value=auto or a backend "
                            "they share")
    static = []
    if settings.likelihood.enabled and settings.limits.enabled:   # one likelihood per backend grid (realdata.static)
        keep = {id(r) for r, _, _ in analysed
                if len(analysed) == 1 or whiteness_gate(r.summary, settings.check) is None}
        static = static_limits([a for a in analysed if id(a[0]) in keep], physics, settings.likelihood,
                               settings.limits.masses_per_channel, np.random.default_rng([settings.seed, 18]))
    coverage, selection = _coverage(settings, physics, static, analysed, results)
    written: list[Path] = []
    with staged_outputs(folder, written) as stage:      # all files or none (axionml.realdata.outputs)
        if static:
            report.write_csv_atomic(stage / "static.limits.csv", [row for s in static for row in s.rows()])
            report.write_json_atomic(stage / "static.summary.json",
                                     static_summary(static, settings.limits.report_positions))
            report.write_csv_atomic(stage / "static.information.csv", [r for s in static for r in s.information_rows()])
        if coverage:
            report.write_csv_atomic(stage / "coverage.csv", [p.row() for p in coverage])
        if selection:
            report.write_csv_atomic(stage / "per_epoch_selection.csv", [p.row() for p in selection])
        for result, network, limits in results:
            mid = bank_templates(physics, result.curves.freqs_hz, 1, first_offset=0.25)[1]
            grid_rows = [row for st in static if {p.psr for p in st.pulsars} >= {result.psr}
                         and st.backend.rstrip("'") == result.flag_value for row in st.rows()]
            write_pulsar(result, stage, str(physics.convention), limits, mid[mid.shape[0] // 2], network,
                         evaluate.ensemble.min_epochs, grid_rows)
        for data in {r.psr: d for d in datasets for r, _, _ in results if r.psr == d.psr}.values():
            report.write_json_atomic(output_stem(stage, data.psr, "x")
                                     .with_name(f"{safe_name(data.psr)}.noisedict.json"),
                                     enterprise_noise_dict(data.psr, data.white_noise))   # enterprise's names
        if len(results) > 1 or skipped:
            white, excluded = split_by_whiteness([r for r, _, _ in results], settings.check)   # realdata.robust
            rows = combined_limits(white, settings, physics) if settings.limits.enabled and white else []
            if rows:
                report.write_csv_atomic(stage / "combined.limits.csv", rows)
            summary = combined_summary(white, rows, skipped, settings, evaluate.ensemble.min_epochs, excluded)
            report.write_json_atomic(stage / "combined.summary.json", summary)
    log.info("realdata: %d pulsar/backend analyses, %d skipped", len(results), len(skipped))
    return written

