"""Input checks shared by the mushroom-body modules.

Every check raises a one-line
``ValueError("<param>=<value> is invalid: must be <allowed range>")``.
"""

from __future__ import annotations

import numpy as np
import torch

from mbnav.config import fail

__all__ = ["as_codes", "as_pixels", "to_numpy"]


def to_numpy(x, name: str) -> np.ndarray:
    if isinstance(x, torch.Tensor):
        return x.detach().cpu().numpy()
    if isinstance(x, np.ndarray):
        return x
    raise fail(f"type({name})", type(x).__name__, "a torch.Tensor or numpy.ndarray")


def _check_2d(arr: np.ndarray, name: str, n: int | None) -> bool:
    """Check shape (B, n) or (n,) with B ≥ 1; return True if the input was 1-D."""
    width = "n" if n is None else str(n)
    if arr.ndim not in (1, 2) or arr.shape[-1] < 1 or (arr.ndim == 2 and arr.shape[0] < 1):
        raise fail(f"{name}.shape", tuple(arr.shape), f"(B, {width}) with B >= 1, or ({width},)")
    if n is not None and arr.shape[-1] != n:
        raise fail(f"{name}.shape", tuple(arr.shape), f"(B, {n}) or ({n},)")
    return arr.ndim == 1


def as_pixels(x, n_pn: int, name: str = "x") -> tuple[np.ndarray, bool]:
    """Validate encoder input and return it as a (B, n_pn) numpy array (no copy when possible).

    Accepts uint8 or floating input, torch or numpy, shape (B, n_pn) or (n_pn,); floating input must
    be finite. Returns (array, was_1d).
    """
    arr = to_numpy(x, name)
    if not (arr.dtype == np.uint8 or np.issubdtype(arr.dtype, np.floating)):
        raise fail(f"{name}.dtype", str(arr.dtype), "uint8 or a floating dtype")
    was_1d = _check_2d(arr, name, n_pn)
    if arr.dtype != np.uint8 and not np.isfinite(arr).all():
        raise fail(name, "<contains NaN or inf>", "finite pixel values")
    return (arr[None, :] if was_1d else arr), was_1d


def as_codes(codes, n: int | None, name: str = "codes", *, binary: bool | None = None
             ) -> tuple[np.ndarray, bool]:
    """Validate readout input: bool codes (binary) or finite float/uint8 vectors.

    ``binary`` True demands bool, False demands non-bool, None accepts either. Returns
    ((B, n) numpy array, was_1d).
    """
    arr = to_numpy(codes, name)
    is_bool = arr.dtype == np.bool_
    numeric = arr.dtype == np.uint8 or np.issubdtype(arr.dtype, np.floating)
    if binary is True and not is_bool:
        raise fail(f"{name}.dtype", str(arr.dtype), "bool (binary codes)")
    if binary is False and not numeric:
        raise fail(f"{name}.dtype", str(arr.dtype), "uint8 or floating (non-binary codes)")
    if binary is None and not (is_bool or numeric):
        raise fail(f"{name}.dtype", str(arr.dtype), "bool, uint8 or floating")
    was_1d = _check_2d(arr, name, n)
    if numeric and arr.dtype != np.uint8 and not np.isfinite(arr).all():
        raise fail(name, "<contains NaN or inf>", "finite values")
    return (arr[None, :] if was_1d else arr), was_1d
