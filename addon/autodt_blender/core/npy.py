"""Minimal NumPy .npy (format 1.0) reading and writing for float32 and int32 arrays, without NumPy
(Blender's Python has none). Arrays are array.array objects plus a shape tuple."""

import array
import ast
import os
import struct

_MAGIC = b"\x93NUMPY"
_DTYPES = {"f": "<f4", "i": "<i4"}
_TYPECODES = {v: k for k, v in _DTYPES.items()}


def write(path, values, shape):
    """Writes `values` (array.array 'f' or 'i', C order) of `shape` atomically."""
    if values.typecode not in _DTYPES:
        raise ValueError(f"npy: unsupported array type '{values.typecode}'")
    count = 1
    for n in shape:
        count *= n
    if count != len(values):
        raise ValueError(f"npy: {len(values)} values do not fill shape {tuple(shape)}")
    shape_text = repr(tuple(int(n) for n in shape))
    header = "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (_DTYPES[values.typecode], shape_text)
    pad = 64 - (len(_MAGIC) + 4 + len(header) + 1) % 64
    header = header + " " * (pad % 64) + "\n"
    data = values.tobytes() if struct.pack("=I", 1) == struct.pack("<I", 1) else _swapped(values).tobytes()
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "wb") as f:
        f.write(_MAGIC + b"\x01\x00" + struct.pack("<H", len(header)) + header.encode("latin1"))
        f.write(data)
    os.replace(tmp, path)


def read(path):
    """Returns (array.array, shape) of a float32 or int32 C-order .npy file; ValueError otherwise."""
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
        values.frombytes(f.read())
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
