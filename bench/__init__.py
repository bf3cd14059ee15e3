"""Benchmarks of biped-envs: ``python -m bench`` (or ``make bench``); see ``bench/__main__.py``."""
