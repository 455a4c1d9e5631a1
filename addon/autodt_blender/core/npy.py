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
    with open(path, "rb") as f:
        typecode, shape, count = _header(f, path)
        data = f.read()
    values = array.array(typecode)
    values.frombytes(data[:len(data) - len(data) % values.itemsize])
    if len(values) != count:
        raise ValueError(f"{path}: truncated ({len(values)} of {count} values)")
    return _native_order(values), shape


#: Bytes read per step of read_rows_slices (a few milliseconds).
CHUNK_BYTES = 4 << 20


def read_rows_slices(path):
    """Generator (core/slices.py): the rows of a float32 or int32 C-order .npy file (along its first
    axis), each an array.array of its own (no array of the whole file is made and cut up: growing one
    copied it again at every step, 1.2 s for 170 MB), about CHUNK_BYTES per step; returns (rows, shape)."""
    shape, row_iterator = each_row(path)
    rows, read_since_step = [], 0
    for row in row_iterator:
        rows.append(row)
        read_since_step += len(row) * row.itemsize
        if read_since_step >= CHUNK_BYTES:
            read_since_step = 0
            yield
    return rows, shape


def each_row(path):
    """(shape, an iterator of the rows) of a float32 or int32 C-order .npy file: each row (along the
    first axis) read from the file only when it is taken, so that a caller writing them one by one
    never holds the whole file. The header is read at once (ValueError for a file that is not one);
    a truncated row raises ValueError when it is reached."""
    f = open(path, "rb")
    try:
        typecode, shape, count = _header(f, path)
    except BaseException:
        f.close()
        raise
    return shape, _rows(f, path, typecode, shape, count)


def _rows(f, path, typecode, shape, count):
    with f:
        row_count = shape[0] if shape else 1
        row_items = count // row_count if row_count else 0
        for index in range(row_count):
            row = array.array(typecode)
            data = f.read(row_items * row.itemsize)
            if len(data) != row_items * row.itemsize:
                raise ValueError(f"{path}: truncated ({index * row_items + len(data) // row.itemsize} of {count} "
                                 f"values)")
            row.frombytes(data)
            yield _native_order(row)


def _header(f, path):
    """(typecode, shape, value count) from the header of the .npy file open as `f`, left at its data."""
    if f.read(6) != _MAGIC:
        raise ValueError(f"{path}: not an .npy file")
    major = f.read(2)[0]
    size_format = "<H" if major == 1 else "<I"
    (header_len,) = struct.unpack(size_format, f.read(struct.calcsize(size_format)))
    header = ast.literal_eval(f.read(header_len).decode("latin1"))
    descr = header["descr"]
    if descr not in _TYPECODES or header["fortran_order"]:
        raise ValueError(f"{path}: unsupported array type {descr} (need little-endian float32 or int32, C order)")
    shape = tuple(header["shape"])
    count = 1
    for n in shape:
        count *= n
    return _TYPECODES[descr], shape, count


def _native_order(values):
    return values if struct.pack("=I", 1) == struct.pack("<I", 1) else _swapped(values)


def _swapped(values):
    out = array.array(values.typecode, values)
    out.byteswap()
    return out
