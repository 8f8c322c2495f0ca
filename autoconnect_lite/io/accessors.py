"""Reading glTF buffers and accessors into numpy arrays.

An accessor is a typed view into a buffer: ``count`` elements of ``type`` (``VEC3``,
``MAT4`` ...) whose components are ``componentType`` (float32, uint8 ...), laid out
``byteStride`` bytes apart inside a buffer view. Integer components may be
``normalized`` (mapped to [0, 1] or [-1, 1]), and a ``sparse`` block may overwrite some
elements. This module decodes all of that with numpy, checking every offset against the
buffer so that a truncated file gives a clear error instead of garbage.
"""

from __future__ import annotations

from pathlib import Path
from urllib.parse import unquote

import numpy as np

from .errors import CharacterFileError

#: glTF componentType -> little-endian numpy dtype.
COMPONENT_DTYPES = {
    5120: np.dtype("<i1"),
    5121: np.dtype("<u1"),
    5122: np.dtype("<i2"),
    5123: np.dtype("<u2"),
    5125: np.dtype("<u4"),
    5126: np.dtype("<f4"),
}
#: glTF accessor type -> number of components.
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
#: Divisor of normalized integer components (glTF 2.0 §3.11): ``max(c / d, -1)``.
_NORMALIZERS = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}


def load_buffers(gltf, path: Path) -> list[bytes]:
    """The bytes of every buffer of a glTF asset, fetched by pygltflib.

    Parameters
    ----------
    gltf : pygltflib.GLTF2
        From :func:`.gltf_load.parse_gltf_file` (which says where external files are).
    path : Path
        The file, for relative URIs (percent-decoded here) and error messages.

    Returns
    -------
    list of bytes
        One entry per ``gltf.buffers`` item, at least ``byteLength`` long.
    """
    out = []
    for i, buf in enumerate(gltf.buffers):
        uri = buf.uri
        if uri is None and gltf.binary_blob() is None:
            raise CharacterFileError(path, f"buffer {i} has no uri and there is no GLB BIN chunk")
        if uri is not None and not uri.startswith("data:"):
            uri = unquote(uri)
            if not (path.parent / uri).is_file():
                raise CharacterFileError(
                    path, f"buffer {i} refers to {buf.uri!r}, which does not exist"
                )
        try:
            data = gltf.get_data_from_buffer_uri(uri)
        except ValueError as exc:  # the data URI decoder's error
            raise CharacterFileError(path, f"buffer {i} has {exc}") from None
        if len(data) < (buf.byteLength or 0):
            raise CharacterFileError(
                path,
                f"buffer {i} is truncated: {len(data)} bytes, but byteLength says {buf.byteLength}",
            )
        out.append(data)
    return out


class AccessorReader:
    """Decodes accessors of one glTF asset.

    Parameters
    ----------
    gltf : pygltflib.GLTF2
        The asset.
    buffers : list of bytes
        From :func:`load_buffers`.
    path : Path
        Named in error messages.
    """

    def __init__(self, gltf, buffers: list[bytes], path: Path):
        self.gltf = gltf
        self.accessors = gltf.accessors or []
        self.views = gltf.bufferViews or []
        self.buffers = buffers
        self.path = path

    def read(self, index: int) -> np.ndarray:
        """Accessor ``index`` as an array of shape ``(count, n_components)``.

        Floats come back as float64, normalized integers as float64 in their range,
        other integers as int64. ``MAT4`` elements are 16 column-major components.
        """
        if not 0 <= index < len(self.accessors):
            raise self._error(f"accessor {index} does not exist ({len(self.accessors)} accessors)")
        acc = self.accessors[index]
        ctype = acc.componentType
        if ctype not in COMPONENT_DTYPES or acc.type not in TYPE_SIZES:
            raise self._error(
                f"accessor {index} has unsupported componentType {ctype} / type {acc.type!r}"
            )
        dtype = COMPONENT_DTYPES[ctype]
        n_comp = TYPE_SIZES[acc.type]
        if acc.type in ("MAT2", "MAT3") and dtype.itemsize < 4:
            raise self._error(f"accessor {index}: padded {acc.type} of {dtype} is not supported")
        count = int(acc.count)
        if acc.bufferView is None:
            raw = np.zeros((count, n_comp), dtype=dtype)
        else:
            raw = self._view(acc.bufferView, acc.byteOffset or 0, count, dtype, n_comp, index)
        if acc.sparse is not None and acc.sparse.count:
            raw = self._apply_sparse(acc, raw, dtype, n_comp, index)
        if dtype.kind == "f":
            return raw.astype(np.float64)
        if acc.normalized:
            return np.maximum(raw.astype(np.float64) / _NORMALIZERS[ctype], -1.0)
        return raw.astype(np.int64)

    # ------------------------------------------------------------------ internals
    def _error(self, problem: str) -> CharacterFileError:
        return CharacterFileError(self.path, problem)

    def _view(self, view_index, offset, count, dtype, n_comp, acc_index, stride=None):
        views = self.views
        if not 0 <= view_index < len(views):
            raise self._error(f"accessor {acc_index} uses missing bufferView {view_index}")
        view = views[view_index]
        if not 0 <= view.buffer < len(self.buffers):
            raise self._error(f"bufferView {view_index} uses missing buffer {view.buffer}")
        elem = dtype.itemsize * n_comp
        stride = stride or view.byteStride or elem
        start = (view.byteOffset or 0) + offset
        view_end = (view.byteOffset or 0) + view.byteLength
        need = start + (stride * (count - 1) + elem if count else 0)
        if need > view_end or view_end > len(self.buffers[view.buffer]):
            raise self._error(
                f"accessor {acc_index} reads past the end of its data (needs byte {need}, "
                f"bufferView {view_index} ends at {view_end}, buffer has "
                f"{len(self.buffers[view.buffer])} bytes): the file is truncated or corrupt"
            )
        if count == 0:
            return np.zeros((0, n_comp), dtype=dtype)
        arr = np.ndarray(
            shape=(count, n_comp),
            dtype=dtype,
            buffer=self.buffers[view.buffer],
            offset=start,
            strides=(stride, dtype.itemsize),
        )
        return arr.copy()

    def _apply_sparse(self, acc, raw, dtype, n_comp, acc_index):
        sparse = acc.sparse
        idx_type = sparse.indices.componentType
        if idx_type not in (5121, 5123, 5125):
            raise self._error(f"accessor {acc_index}: sparse indices of type {idx_type}")
        idx = self._view(
            sparse.indices.bufferView,
            sparse.indices.byteOffset or 0,
            sparse.count,
            COMPONENT_DTYPES[idx_type],
            1,
            acc_index,
            stride=COMPONENT_DTYPES[idx_type].itemsize,
        )[:, 0].astype(np.int64)
        if (idx >= len(raw)).any():
            raise self._error(f"accessor {acc_index}: sparse index beyond count {len(raw)}")
        values = self._view(
            sparse.values.bufferView,
            sparse.values.byteOffset or 0,
            sparse.count,
            dtype,
            n_comp,
            acc_index,
            stride=dtype.itemsize * n_comp,
        )
        out = raw.copy()
        out[idx] = values
        return out
