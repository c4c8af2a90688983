"""Continuum model of segregation and diffusion in a 1-D chute layer."""
