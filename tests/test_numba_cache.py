"""The compiled kernels and numba's on-disk cache (``cache=True``): numba decides whether a cached
kernel is still valid from its own source file alone, so a cached kernel that calls a kernel of
another module would keep running that kernel's old machine code after the other module
changed. Every kernel here therefore calls only kernels of its own module."""

from __future__ import annotations

import importlib
import types
from pathlib import Path

from numba.core.registry import CPUDispatcher

PACKAGES = ("envs", "estimators", "baselines")


def _modules():
    root = Path(importlib.import_module("mavsoccer.envs").__file__).parents[1]
    for folder in PACKAGES:
        for path in sorted((root / folder).rglob("*.py")):
            name = ".".join(("mavsoccer", *path.relative_to(root).with_suffix("").parts))
            yield importlib.import_module(name.removesuffix(".__init__"))


def _global_names(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _global_names(const)
    return names


def test_no_compiled_kernel_calls_a_kernel_of_another_module():
    kernels, crossing = 0, []
    for module in _modules():
        for name, kernel in vars(module).items():
            if not (isinstance(kernel, CPUDispatcher)
                    and kernel.py_func.__module__ == module.__name__):
                continue
            kernels += 1
            for called in _global_names(kernel.py_func.__code__):
                other = kernel.py_func.__globals__.get(called)
                if (isinstance(other, CPUDispatcher)
                        and other.py_func.__module__ != module.__name__):
                    crossing.append(f"{module.__name__}.{name} -> "
                                    f"{other.py_func.__module__}.{called}")
    assert kernels >= 40  # the audit sees the package's kernels
    assert not crossing, crossing
