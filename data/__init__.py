"""Reference DEM fields, one ``<scene-id>.nc`` per scene (installed as package data of pysegregate).

``data/`` holds the current campaign (config/reference.yaml), ``data/v1/`` the first one
(config/reference-v1.yaml), ``data/mixtures/`` the mixtures of N species (config/mixtures.yaml). Read them with :mod:`pysegregate.data`; rebuild them from a campaign's
``results/`` with ``snakemake ship_data --configfile config/reference.yaml``.
"""
