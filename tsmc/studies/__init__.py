"""Studies: grids of gains and options, random draws, executors, the Parquet store."""

from .study import Study, draws, fingerprint, load_spec, sample_seed, sweep

__all__ = ["Study", "draws", "fingerprint", "load_spec", "sample_seed", "sweep"]
