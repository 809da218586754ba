"""File-level safety: atomic writes (:mod:`axionml.io.atomic`) and array checksums (:mod:`axionml.io.checksum`)."""
