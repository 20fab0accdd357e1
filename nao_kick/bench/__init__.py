"""Benchmarks: they print figures and write JSON; they are not tests. Run with ``nao-kick bench NAME``."""
