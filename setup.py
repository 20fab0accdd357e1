"""Build of the optional compiled WBOSC core (controllers/wbosc_core.cpp); everything else is in pyproject.toml.

The core compiles against the Pinocchio headers and library of the ``pin`` wheel (its cmeel prefix), the
Eigen headers of ``cmeel-eigen`` and pybind11. It is optional: where it does not build, the install goes on
and the controllers run the Python implementation (``WboscConfig.backend``).
"""

import importlib.util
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


prefix = cmeel_prefix()
core = Pybind11Extension(
    "controllers._wbosc_core",
    ["controllers/wbosc_core.cpp"],
    include_dirs=[str(prefix / "include"), str(prefix / "include" / "eigen3")],
    library_dirs=[str(prefix / "lib")],
    libraries=["pinocchio_default"],
    # the build's prefix, and the installed wheel's next to this package (libpinocchio_default is loaded anyway
    # once pinocchio is imported, which controllers/compiled.py does first)
    runtime_library_dirs=[str(prefix / "lib"), "$ORIGIN/../cmeel.prefix/lib"],
    define_macros=[("BOOST_MPL_LIMIT_LIST_SIZE", "30"), ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                   ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None), ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                   ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None), ("NDEBUG", None)],
    extra_compile_args=["-O3"],
    cxx_std=17,
)
core.optional = True
setup(ext_modules=[core])
