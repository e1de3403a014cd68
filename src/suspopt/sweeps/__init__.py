"""Sweeps: whole design grids x roads x speeds (:mod:`.grid`), cut into fixed-size blocks
(:mod:`.blocks`, the quarter car's; :mod:`.linear`, any other model's, with the kernel the
spectra registry gives its class) and run past one machine on dask.distributed
(:mod:`.distributed`)."""
