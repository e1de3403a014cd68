"""Sweeps: whole design grids x roads x speeds (:mod:`.grid`), cut into fixed-size blocks
(:mod:`.blocks`, the half car's in :mod:`.half_car`) and run past one machine on
dask.distributed (:mod:`.distributed`)."""
