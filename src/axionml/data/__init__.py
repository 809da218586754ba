"""Curve sets: the HDF5 data contract, signal injection and the SNR-tiered set builder."""
