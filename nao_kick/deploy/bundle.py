"""A robot bundle (``nao-kick export``), read on the robot: numpy only, ONNX Runtime where it is installed.

``load_bundle(dir)`` checks the contract's format and that every file it lists is there with its SHA-256, and
refuses otherwise with what is wrong. ``Bundle.residual("onnx" | "numpy")`` is the exported network as a callable
residual observation → residual action (float32): ONNX Runtime, or ``NumpyResidual``, the same arithmetic in
numpy for robots without ONNX Runtime.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import onnxruntime as ort

CONTRACT_FILE = "contract.json"
CONTRACT_FORMAT = "nao-kick-bundle"
CONTRACT_VERSION = 2  # 2: the base WBOSC's fingerprint ("base") replaces its configuration and hashes
ONNX_FILE = "residual.onnx"
NUMPY_FILE = "residual.npz"
ONNX_INPUT, ONNX_OUTPUT = "observation", "residual"  # the network's tensors (export.py names them)


class NumpyResidual:
    """The exported network in numpy: normalize and clip (float64), the layers (float32), then tanh or the clip to
    [−1, 1]."""

    def __init__(self, path: Path | str) -> None:
        with np.load(path) as z:
            self.mean, self.std, self.clip = z["mean"], z["std"], float(z["clip"])
            self.tanh = bool(z["tanh"])
            self.ops = [str(op) for op in z["ops"]]
            self.params = {k: z[k] for k in z.files if k[0] in "wb" and k[1:].isdigit()}

    def __call__(self, z: np.ndarray) -> np.ndarray:
        x = np.clip((np.asarray(z, np.float32).astype(np.float64) - self.mean) / self.std, -self.clip,
                    self.clip).astype(np.float32)
        for i, op in enumerate(self.ops):
            if op == "linear":
                x = x @ self.params[f"w{i}"].T + self.params[f"b{i}"]
            elif op == "tanh":
                x = np.tanh(x)
            elif op == "relu":
                x = np.maximum(x, 0.0)
            else:
                raise ValueError(f"unknown layer {op!r}")
        return (np.tanh(x) if self.tanh else np.clip(x, -1.0, 1.0)).astype(np.float32)


def bound_run(session: ort.InferenceSession, binding: ort.IOBinding, options: ort.RunOptions) -> Callable[[], None]:
    """The session's run on ``binding``: through its C++ object where this onnxruntime exposes it (``_sess``,
    ``_iobinding``: private, skipping the wrapper's per-call checks), else the public ``run_with_iobinding``."""
    inner, bound = getattr(session, "_sess", None), getattr(binding, "_iobinding", None)
    if inner is not None and bound is not None and hasattr(inner, "run_with_iobinding"):
        return partial(inner.run_with_iobinding, bound, options)
    return partial(session.run_with_iobinding, binding, options)


class OnnxResidual:
    """The exported network on ONNX Runtime (one thread: the control cycle's core). One observation of the
    network's size runs on input and output buffers bound once (an ``IOBinding``: no tensors made per call, about
    half of ``run``'s overhead), on the session's C++ object with run options made once (the Python wrapper's
    checks, for WebGPU graph capture, and the default options made per call cost ≈ 7 µs of 35 in the runtime's
    cycle); anything else (a batch) through ``run``."""

    def __init__(self, path: Path | str) -> None:
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = 1
        self.session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        (_, size), (_, actions) = self.session.get_inputs()[0].shape, self.session.get_outputs()[0].shape
        self._input, self._output = np.zeros((1, size), np.float32), np.zeros((1, actions), np.float32)
        self._binding = self.session.io_binding()
        self._binding.bind_cpu_input(ONNX_INPUT, self._input)
        self._binding.bind_output(ONNX_OUTPUT, "cpu", 0, np.float32, self._output.shape, self._output.ctypes.data)
        self._run = bound_run(self.session, self._binding, ort.RunOptions())

    def __call__(self, z: np.ndarray) -> np.ndarray:
        x = np.asarray(z, np.float32)
        if x.shape == self._input.shape[1:]:
            self._input[0] = x
            self._run()
            return self._output[0].copy()
        batch = x.reshape(1, -1) if x.ndim == 1 else x
        out = self.session.run(None, {ONNX_INPUT: batch})[0]
        return out[0] if x.ndim == 1 else out


@dataclass
class Bundle:
    path: Path
    contract: dict

    def residual(self, backend: str = "onnx") -> OnnxResidual | NumpyResidual:
        if backend == "onnx":
            return OnnxResidual(self.path / ONNX_FILE)
        if backend == "numpy":
            return NumpyResidual(self.path / NUMPY_FILE)
        raise ValueError(f"backend must be 'onnx' or 'numpy', got {backend!r}")


def load_bundle(path: Path | str) -> Bundle:
    """A bundle, checked (``ValueError`` naming the problem: no contract, another format, a missing or changed
    file)."""
    path = Path(path)
    contract_path = path / CONTRACT_FILE
    if not contract_path.is_file():
        raise ValueError(f"{path} is not a bundle: no {CONTRACT_FILE}")
    try:
        contract = json.loads(contract_path.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{contract_path} is not valid JSON ({error})") from error
    if contract.get("format") != CONTRACT_FORMAT or contract.get("format_version") != CONTRACT_VERSION:
        raise ValueError(f"{contract_path}: format {contract.get('format')!r} version "
                         f"{contract.get('format_version')!r}; this runtime reads {CONTRACT_FORMAT!r} version "
                         f"{CONTRACT_VERSION}")
    if not isinstance(contract.get("base"), dict):
        raise ValueError(f"{contract_path}: no base WBOSC fingerprint (\"base\")")
    files = contract.get("files", {})
    unlisted = [name for name in (ONNX_FILE, NUMPY_FILE) if name not in files]
    if unlisted:
        raise ValueError(f"{contract_path}: the contract lists no hash for {unlisted}")
    for name, digest in files.items():
        file = path / name
        if not file.is_file():
            raise ValueError(f"bundle {path}: {name} is missing")
        if hashlib.sha256(file.read_bytes()).hexdigest() != digest:
            raise ValueError(f"bundle {path}: {name} does not match the contract's SHA-256 (changed or corrupt)")
    return Bundle(path, contract)
