"""Safe on-disk formats for parameters and training state (no pickle anywhere).

* Network parameters go to safetensors: a flat ``{"a/b/kernel": array}`` map, loadable by any
  safetensors reader (numpy, torch) and by :func:`load_params`.
* Whole training states (optimiser moments, counters, PRNG keys) go through flax's msgpack
  serialisation, which restores into a template pytree and so cannot execute code.
Writes are atomic (temporary file + rename) so a run killed mid-write keeps the previous file.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import flax.serialization
import jax
import numpy as np
from flax.traverse_util import flatten_dict, unflatten_dict
from safetensors.numpy import load_file, save

T = TypeVar("T")


def _umask() -> int:
    """The process's umask (reading it means setting it: set it straight back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            # on disk before the rename, so a power loss cannot leave the new name on an empty file
            f.flush()
            os.fsync(f.fileno())
        # mkstemp creates the file 0600: give it the mode a plain open() would, so colleagues can read a shared run
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def save_params(path: str | Path, params: Mapping[str, Any], metadata: Mapping[str, str] | None = None) -> str:
    """Write a nested parameter dict as float32 safetensors; returns the file's sha256."""
    flat = {
        "/".join(k): np.array(v, dtype=np.float32, order="C")  # ascontiguousarray would make a scalar 1-d
        for k, v in flatten_dict(flax.serialization.to_state_dict(params)).items()
    }
    data = canonical_header(save(flat, metadata=dict(metadata or {})))
    atomic_write_bytes(path, data)
    return hashlib.sha256(data).hexdigest()


def canonical_header(data: bytes) -> bytes:
    """The same file with its JSON header's keys sorted.

    safetensors writes the header from a Rust hash map, so the order of the metadata keys (and
    with it the file's sha256, which the behaviour manifest records) changes from save to save
    of the same weights. Sorting keeps the header's length, hence every tensor offset."""
    n = int.from_bytes(data[:8], "little")
    header = json.dumps(json.loads(data[8:8 + n]), sort_keys=True, separators=(",", ":")).encode()
    if len(header) > n:  # cannot happen for the same keys and values; keep the file as written
        return data
    return data[:8] + header.ljust(n) + data[8 + n:]


def load_params(path: str | Path) -> dict[str, Any]:
    flat = load_file(str(path))
    return unflatten_dict({tuple(k.split("/")): v for k, v in flat.items()})


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def params_digest(tree: Any) -> str:
    """sha256 over every array leaf of ``tree`` (its path, dtype, shape and bytes, in the tree's order): the
    same weights give the same digest wherever they were loaded from."""
    digest = hashlib.sha256()
    for path, leaf in jax.tree_util.tree_flatten_with_path(tree)[0]:
        array = np.ascontiguousarray(np.asarray(leaf))
        digest.update(f"{jax.tree_util.keystr(path)}|{array.dtype.str}|{array.shape}|".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def save_state(path: str | Path, state: Any) -> None:
    """Serialise any pytree of arrays (a train state, optimiser state, PRNG keys) with msgpack."""
    state = jax.device_get(state)
    atomic_write_bytes(path, flax.serialization.to_bytes(state))


def load_state(path: str | Path, template: T) -> T:
    """Restore a pytree written by :func:`save_state` into the structure of ``template``."""
    with open(path, "rb") as f:
        return flax.serialization.from_bytes(template, f.read())
