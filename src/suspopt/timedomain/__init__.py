"""Time domain: random road realisations and exact simulation (:mod:`.simulate`; the half car
with its wheelbase delay in :mod:`.half_car`)."""
