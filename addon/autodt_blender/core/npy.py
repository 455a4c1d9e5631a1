"""Minimal NumPy .npy (format 1.0) reading and writing for float32 and int32 arrays, without NumPy
(Blender's Python has none). Arrays are array.array objects plus a shape tuple."""

import array
import ast
import os
import struct

from . import slices

_MAGIC = b"\x93NUMPY"
_DTYPES = {"f": "<f4", "i": "<i4"}
_TYPECODES = {v: k for k, v in _DTYPES.items()}


#: Bytes read or written per step of the sliced functions (a few milliseconds each).
CHUNK_BYTES = 8 << 20


def write(path, values, shape):
    """Writes `values` (array.array 'f' or 'i', C order) of `shape` atomically."""
    slices.finish(write_slices(path, [values], values.typecode, shape))


def write_slices(path, parts, typecode, shape):
    """Generator (core/slices.py): writes the arrays `parts` ('f' or 'i', C order, together filling
    `shape`) one after another, a step each, beside `path` and then renamed to it."""
    if typecode not in _DTYPES:
        raise ValueError(f"npy: unsupported array type '{typecode}'")
    parts = list(parts)
    count = 1
    for n in shape:
        count *= n
    given = sum(len(part) for part in parts)
    if count != given:
        raise ValueError(f"npy: {given} values do not fill shape {tuple(shape)}")
    shape_text = repr(tuple(int(n) for n in shape))
    header = "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (_DTYPES[typecode], shape_text)
    pad = 64 - (len(_MAGIC) + 4 + len(header) + 1) % 64
    header = header + " " * (pad % 64) + "\n"
    little = struct.pack("=I", 1) == struct.pack("<I", 1)
    tmp = f"{path}.tmp-{os.getpid()}"
    try:
        with open(tmp, "wb") as f:
            f.write(_MAGIC + b"\x01\x00" + struct.pack("<H", len(header)) + header.encode("latin1"))
            for part in parts:
                f.write(part if little else _swapped(part))
                yield
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def read(path):
    """Returns (array.array, shape) of a float32 or int32 C-order .npy file; ValueError otherwise."""
    return slices.finish(read_slices(path))


def read_slices(path):
    """Generator (core/slices.py): read(path) a chunk of CHUNK_BYTES per step; returns what read does."""
    with open(path, "rb") as f:
        if f.read(6) != _MAGIC:
            raise ValueError(f"{path}: not an .npy file")
        major = f.read(2)[0]
        size_format = "<H" if major == 1 else "<I"
        (header_len,) = struct.unpack(size_format, f.read(struct.calcsize(size_format)))
        header = ast.literal_eval(f.read(header_len).decode("latin1"))
        descr = header["descr"]
        if descr not in _TYPECODES or header["fortran_order"]:
            raise ValueError(f"{path}: unsupported array type {descr} (need little-endian float32 or int32, C order)")
        values = array.array(_TYPECODES[descr])
        while True:
            chunk = f.read(CHUNK_BYTES)
            if not chunk:
                break
            if len(chunk) % values.itemsize:  # a truncated file's last item
                chunk = chunk[:len(chunk) - len(chunk) % values.itemsize]
            values.frombytes(chunk)
            yield
    shape = tuple(header["shape"])
    count = 1
    for n in shape:
        count *= n
    if len(values) != count:
        raise ValueError(f"{path}: truncated ({len(values)} of {count} values)")
    if struct.pack("=I", 1) != struct.pack("<I", 1):
        values = _swapped(values)
    return values, shape


def _swapped(values):
    out = array.array(values.typecode, values)
    out.byteswap()
    return out
