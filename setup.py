"""Build of the optional compiled WBOSC core (nao_kick/controllers/wbosc_core.cpp); the rest is in pyproject.toml.

The core compiles against the Pinocchio headers of the ``pin`` wheel (its cmeel prefix), the Eigen headers
of ``cmeel-eigen`` and pybind11, with AVX2 + FMA where the building CPU has them (build it where it runs), or
for the CPU ``NAO_KICK_TARGET_CPU`` names (``silvermont``: the NAO V6). It is
optional: where it does not build, the install goes on and the controllers run the Python
implementation (``WboscConfig.backend``).
"""

import importlib.util
import os
import sysconfig
from pathlib import Path

from pybind11.setup_helpers import Pybind11Extension
from setuptools import setup


def cmeel_prefix() -> Path:
    """The ``pin`` wheel's prefix (include/, lib/): its Python package lies in prefix/lib/pythonX.Y/site-packages."""
    spec = importlib.util.find_spec("pinocchio")
    if spec is not None and spec.origin is not None and "cmeel.prefix" in spec.origin:
        return Path(spec.origin).parents[4]
    return Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"


TARGET_CPU_ENV = "NAO_KICK_TARGET_CPU"  # "silvermont": build for the NAO V6's Atom E3845 (SSE4.2, no AVX)


def vector_flags() -> list[str]:
    """``-march=$NAO_KICK_TARGET_CPU`` when set (``silvermont`` for the robot: the build runs on any newer x86 too);
    else AVX2 + FMA where this x86 CPU has them. Not ``-march=native``: on AVX-512 CPUs Eigen's 8-wide packets make
    the WBOSC's 25 × 25 products and factorizations slower (on this machine, warm: the solve 41 → 38 µs and the
    dynamics update 25 → 23 µs with AVX2)."""
    target = os.environ.get(TARGET_CPU_ENV)
    if target:
        return [f"-march={target}", f"-mtune={target}"]
    try:
        flags = next(line for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("flags"))
    except (OSError, StopIteration):
        return []
    return ["-mavx2", "-mfma"] if {"avx2", "fma"} <= set(flags.split()) else []


prefix = cmeel_prefix()
core = Pybind11Extension(
    "nao_kick.controllers._wbosc_core",
    ["nao_kick/controllers/wbosc_core.cpp"],
    depends=["nao_kick/controllers/wbosc_core.hpp", "nao_kick/controllers/kick_cycle.hpp"],
    include_dirs=[str(prefix / "include"), str(prefix / "include" / "eigen3")],
    # Pinocchio header-only (its templates instantiated here, nothing linked from libpinocchio_default): the
    # core may then use this CPU's vector instructions without breaking Eigen's alignment ABI with the library
    define_macros=[("BOOST_MPL_LIMIT_LIST_SIZE", "30"), ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                   ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None), ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                   ("NDEBUG", None)],
    extra_compile_args=["-O3", *vector_flags()],
    cxx_std=17,
)
core.optional = True
setup(ext_modules=[core])
