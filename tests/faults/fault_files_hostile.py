"""The hostile files of the table's second round: tim/par files that INCLUDE devices, FIFOs and cycles,
HDF5 files that point elsewhere, files that declare more than they hold, and timing input no pulsar has."""

from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path

import h5py
import numpy as np

#: TOA lines of the short B1855+09 tim (enough for PINT, quick to read).
N_SHORT_TOAS = 300


def _short_tim(tim_text: str) -> str:
    lines, n = [], 0
    for line in tim_text.splitlines():
        words = line.split()
        is_toa = len(words) >= 5 and not line.startswith(("C ", "#")) and words[0].upper() not in ("FORMAT", "MODE")
        if is_toa:
            n += 1
            if n > N_SHORT_TOAS:
                continue
        lines.append(line)
    return "\n".join(lines) + "\n"


def _replace_toa_field(text: str, index: int, value: str, which: int = 0) -> str:
    """``text`` with field ``index`` of TOA line ``which`` replaced by ``value``."""
    lines, seen = text.splitlines(), -1
    for k, line in enumerate(lines):
        words = line.split()
        if len(words) >= 5 and not line.startswith(("C ", "#")) and words[0].upper() not in ("FORMAT", "MODE"):
            seen += 1
            if seen == which:
                words[index] = value
                lines[k] = " ".join(words)
                break
    return "\n".join(lines) + "\n"


def _with_tim_line(text: str, extra: str) -> str:
    """``text`` with ``extra`` right after its ``FORMAT 1`` line."""
    return text.replace("FORMAT 1\n", f"FORMAT 1\n{extra}\n", 1)


def _h5_with(path: Path, freqs: np.ndarray, make_x) -> str:
    with h5py.File(path, "w") as h5:
        h5.create_dataset("freqs_hz", data=freqs)
        make_x(h5)
    return str(path)


def make_hostile_files(folder: Path, files: dict[str, str], freqs_hz: np.ndarray, ckpt: Path) -> dict[str, str]:
    """Write the round-two files into ``folder``; return their placeholder -> path mapping."""
    out: dict[str, str] = {}
    folder.mkdir(parents=True, exist_ok=True)
    par_text = Path(files["b1855_par"]).read_text()
    tim_text = _short_tim(Path(files["b1855_tim"]).read_text())

    def write(name: str, text: str | bytes) -> str:
        path = folder / name
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        out[name.replace(".", "_")] = str(path)
        return str(path)

    write("short.tim", tim_text)
    fifo = folder / "pipe.fifo"
    os.mkfifo(fifo)
    out["fifo"] = str(fifo)
    fifo_h5 = folder / "pipe.h5"
    os.mkfifo(fifo_h5)
    out["fifo_h5"] = str(fifo_h5)
    # --- text inputs: INCLUDE of devices, FIFOs, system files, cycles; BOM; too large
    write("inc_zero.tim", _with_tim_line(tim_text, "INCLUDE /dev/zero"))
    write("inc_fifo.tim", _with_tim_line(tim_text, f"INCLUDE {fifo}"))
    write("inc_system.tim", _with_tim_line(tim_text, "INCLUDE /etc/passwd"))
    write("inc_missing.tim", _with_tim_line(tim_text, "INCLUDE no_such_part.tim"))
    write("inc_cycle.tim", _with_tim_line(tim_text, "INCLUDE inc_cycle.tim"))
    write("inc_folder.tim", _with_tim_line(tim_text, f"INCLUDE {folder}"))
    write("bom.tim", b"\xef\xbb\xbf" + tim_text.encode())
    write("bom.par", b"\xef\xbb\xbf" + par_text.encode())
    write("utf16.tim", tim_text.encode("utf-16"))
    huge = folder / "huge.tim"
    with open(huge, "wb") as f:   # sparse: declares 65 MiB without writing them
        f.truncate(65 << 20)
    out["huge_tim"] = str(huge)
    # --- nonsense timing input PINT accepts
    lines = [line for line in par_text.splitlines() if not line.startswith("F0 ")]
    write("f0_huge.par", "\n".join(lines + ["F0 1e10 1"]) + "\n")
    write("f0_tiny.par", "\n".join(lines + ["F0 1e-6 1"]) + "\n")
    psr_line = next(line for line in par_text.splitlines() if line.split()[:1] in (["PSR"], ["PSRJ"]))
    write("esc_name.par", par_text.replace(psr_line, f"PSR \x1b[2J\x1b[31m{psr_line.split()[1]}\x1b[0m"))
    write("unknown_keys.par", par_text + "".join(f"NOSUCHKEY{k} {k}\n" for k in range(100_000)))
    write("tiny_error.tim", _replace_toa_field(tim_text, 3, "1e-30"))
    write("huge_error.tim", _replace_toa_field(tim_text, 3, "1e9"))
    write("efac_huge.tim", _with_tim_line(tim_text, "EFAC 1e30"))
    write("efac_tiny.tim", _with_tim_line(tim_text, "EFAC 1e-30"))
    write("freq_huge.tim", _replace_toa_field(tim_text, 1, "1e24"))
    write("mjd_negative.tim", _replace_toa_field(tim_text, 2, "-100.5"))
    write("mjd_future.tim", _replace_toa_field(tim_text, 2, "416794.5"))
    write("esc_flag.tim", tim_text.replace(" -f ", " -f \x1b[2J", 1))
    part = folder / "emax_part.tim"   # an INCLUDEd part whose EMAX makes PINT drop most of its TOAs
    part.write_text(_with_tim_line(tim_text, "EMAX 1.0"))
    write("inc_emax.tim", "FORMAT 1\nINCLUDE emax_part.tim\n")
    # --- two pulsars whose names sanitise alike, in one folder
    pair_dir = folder / "same_names"
    pair_dir.mkdir(exist_ok=True)
    for stem, psr in (("a", "J1/2"), ("b", "J1_2")):
        (pair_dir / f"{stem}.par").write_text(par_text.replace(psr_line, f"PSR {psr}"))
        (pair_dir / f"{stem}.tim").write_text(Path(files["b1855_tim"]).read_text())   # L-wide_PUPPI TOAs too
    out["same_names"] = str(pair_dir)
    # --- HDF5 inputs that point elsewhere
    rng = np.random.default_rng(1)
    x = rng.normal(size=(6, freqs_hz.size)).astype(np.float32)
    good = files["good_h5"]
    out["h5_external_link"] = _h5_with(folder / "external_link.h5", freqs_hz,
                                       lambda h5: h5.__setitem__("x", h5py.ExternalLink(good, "/x")))
    out["h5_link_to_fifo"] = _h5_with(folder / "link_to_fifo.h5", freqs_hz,
                                      lambda h5: h5.__setitem__("x", h5py.ExternalLink(str(fifo_h5), "/x")))
    out["h5_soft_cycle"] = _h5_with(folder / "soft_cycle.h5", freqs_hz, lambda h5: (
        h5.__setitem__("x", h5py.SoftLink("/y")), h5.__setitem__("y", h5py.SoftLink("/x"))))

    def virtual(source: str):
        def make(h5):
            layout = h5py.VirtualLayout(shape=x.shape, dtype=np.float32)
            layout[:] = h5py.VirtualSource(source, "x", shape=x.shape)
            h5.create_virtual_dataset("x", layout, fillvalue=0.0)
        return make
    out["h5_virtual"] = _h5_with(folder / "virtual.h5", freqs_hz, virtual(good))
    out["h5_virtual_missing"] = _h5_with(folder / "virtual_missing.h5", freqs_hz, virtual(str(folder / "gone.h5")))
    n_rows = max(1, os.path.getsize("/etc/passwd") // (4 * freqs_hz.size))
    out["h5_external_storage"] = _h5_with(folder / "external_storage.h5", freqs_hz, lambda h5: h5.create_dataset(
        "x", shape=(n_rows, freqs_hz.size), dtype=np.float32,
        external=[("/etc/passwd", 0, 4 * n_rows * freqs_hz.size)]))
    out["h5_wide"] = _h5_with(folder / "wide.h5", freqs_hz, lambda h5: h5.create_dataset(
        "x", shape=(10, freqs_hz.size + 1), dtype=np.float32))
    out["h5_gzip_declared"] = _h5_with(folder / "gzip_declared.h5", freqs_hz, lambda h5: h5.create_dataset(
        "x", shape=(25_000_000, freqs_hz.size), dtype=np.float32, chunks=(65536, freqs_hz.size), compression="gzip"))
    # --- checkpoints that declare more than they hold
    data = Path(ckpt).read_bytes()
    bomb = io.BytesIO(data)
    with zipfile.ZipFile(bomb, "a", compression=zipfile.ZIP_DEFLATED) as archive:
        prefix = archive.namelist()[0].split("/")[0]
        archive.writestr(f"{prefix}/data/padding", b"\0" * (64 << 20))   # 64 MiB of zeros, ~64 KB deflated
    write("inflating.ckpt", bomb.getvalue())
    import torch

    wide = torch.load(ckpt, map_location="cpu", weights_only=True)
    wide["hyper_parameters"]["model"] = {**wide["hyper_parameters"]["model"], "lstm_hidden": 6000}
    torch.save(wide, folder / "wide_lstm.ckpt")
    out["wide_lstm_ckpt"] = str(folder / "wide_lstm.ckpt")
    # --- config files, sweeps, noise models
    conf = folder / "broken_conf" / "experiment"
    conf.mkdir(parents=True, exist_ok=True)
    (conf / "broken.yaml").write_text("defaults:\n  - override /model: [attention_inception\nseed: 1\n")
    out["broken_conf"] = str(folder / "broken_conf")
    summary = {"stages": {"pretrain": {"best": 0.5}}, "run": ["extremely_low"],
               "settings": {"extremely_low": {"label_fraction": 1.0}}}
    deep = "[" * 100_000 + "]" * 100_000
    variants = {"sweep_run_empty": json.dumps({**summary, "run": []}),
                "sweep_run_string": json.dumps({**summary, "run": "extremely_low"}),
                "sweep_label_inf": json.dumps(summary).replace("1.0", "Infinity"),
                "sweep_label_negative": json.dumps(summary).replace("1.0", "-5"),
                "sweep_deep": json.dumps({**summary, "run": "@"}).replace('"@"', deep)}
    for name, text in variants.items():
        variant = folder / name / "full"
        (variant / "checkpoints").mkdir(parents=True, exist_ok=True)
        (variant / "checkpoints" / "final.ckpt").write_bytes(data)
        (variant / "curriculum.json").write_text(text)
        out[name] = str(folder / name)
    noise = json.loads(Path(files["noise_json"]).read_text())
    (folder / "deep.noise.json").write_text(json.dumps({**noise, "psr": "@"}).replace('"@"', deep))
    out["noise_json_deep"] = str(folder / "deep.noise.json")
    # --- output paths
    loop = folder / "loop"
    os.symlink(loop, loop)   # a symbolic link to itself
    out["loop"] = str(loop)
    out["long_name"] = "n" * 300   # longer than NAME_MAX (255 bytes)
    return out
