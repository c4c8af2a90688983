"""LAMMPS input templates (installed as package data of pysegregate)."""
