"""Offscreen rendering with fast visual settings (no multisampling, no shadows, no reflections, coarse
tessellation).

Headless by default: ``nao_kick.env`` sets ``MUJOCO_GL=egl`` unless it is already set (it must be set
before ``mujoco`` is first imported).
"""

from __future__ import annotations

import os

import mujoco


def make_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` with fast settings; ``RuntimeError`` explaining the fix if no GL is available."""
    model.vis.quality.offsamples = 0
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # the GL backends raise a variety of types
        import nao_kick.env

        backend = os.environ.get("MUJOCO_GL", "(unset)")
        hint = (" mujoco was imported before nao_kick.env, so MUJOCO_GL=egl came too late: import nao_kick.env "
                "first or export MUJOCO_GL=egl." if nao_kick.env.MUJOCO_IMPORTED_BEFORE_GL_SETUP else "")
        raise RuntimeError(
            f"no OpenGL backend for offscreen rendering (MUJOCO_GL={backend}): {exc}.{hint} Headless machines "
            "need EGL (Debian: libegl1 libegl-mesa0 libgl1-mesa-dri) with MUJOCO_GL=egl, or OSMesa (libosmesa6) "
            "with MUJOCO_GL=osmesa, set before mujoco is imported.") from exc
    for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
        renderer.scene.flags[flag] = 0
    return renderer
