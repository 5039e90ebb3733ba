"""Compiled kernels on plain float arrays (numba): no objects, SI units, no I/O.

Layering rule (checked by a test): nothing in ``auvkit.core`` imports matplotlib,
the CLI, pydantic or any other auvkit package outside ``core``.
"""
