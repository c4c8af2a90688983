"""JSON Schemas of scenes and workflow configs (installed as package data of pysegregate)."""
