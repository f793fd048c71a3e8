# SPDX-License-Identifier: MIT OR Apache-2.0
"""A small OpenEXR reader (numpy only): single-part scan-line or one-level tiled files with
NONE, RLE, ZIPS or ZIP compression and HALF, FLOAT or UINT channels. That covers what
`pathspace render` writes (RLE, 64 x 64 tiles) and what Blender writes with the ZIP, RLE or no
codec, so the add-on needs no OpenEXR binding: Blender's own image loader reads only the first
layer of a multi-layer file, and pathspace writes each LPE layer as `NAME.R/G/B`.
"""

import struct
import zlib

import numpy as np

_MAGIC = 20000630
_TYPES = {0: np.dtype("<u4"), 1: np.dtype("<f2"), 2: np.dtype("<f4")}
_LINES = {0: 1, 1: 1, 2: 1, 3: 16}
_NAMES = {0: "NONE", 1: "RLE", 2: "ZIPS", 3: "ZIP", 4: "PIZ", 5: "PXR24", 6: "B44", 7: "B44A",
          8: "DWAA", 9: "DWAB"}


class ExrError(ValueError):
    pass


def _cstr(buf, pos):
    end = buf.index(b"\0", pos)
    return buf[pos:end].decode("latin-1"), end + 1


def _header(buf):
    magic, version = struct.unpack_from("<ii", buf, 0)
    if magic != _MAGIC:
        raise ExrError("not an OpenEXR file")
    if version & 0x800 or version & 0x1000:
        raise ExrError("deep and multi-part EXR files are not supported")
    tiled = bool(version & 0x200)
    pos, attrs = 8, {}
    while True:
        name, pos = _cstr(buf, pos)
        if not name:
            break
        typ, pos = _cstr(buf, pos)
        (size,) = struct.unpack_from("<i", buf, pos)
        pos += 4
        attrs[name] = (typ, buf[pos:pos + size])
        pos += size
    return tiled, attrs, pos


def _channels(raw):
    out, pos = [], 0
    while raw[pos] != 0:
        name, pos = _cstr(raw, pos)
        ptype, _lin, xs, ys = struct.unpack_from("<iB3xii", raw, pos)
        pos += 16
        if xs != 1 or ys != 1:
            raise ExrError(f"channel {name}: subsampled channels are not supported")
        out.append((name, ptype))
    return out


def _rle(data, expected):
    out = bytearray()
    src = memoryview(data)
    i, n = 0, len(src)
    while i < n:
        c = src[i]
        if c > 127:  # negative count: a literal run of -c bytes
            k = 256 - c
            out += src[i + 1:i + 1 + k]
            i += 1 + k
        else:
            out += bytes((src[i + 1],)) * (c + 1)
            i += 2
    if len(out) != expected:
        raise ExrError("corrupt RLE block")
    return bytes(out)


def _unpredict(raw):
    t = np.frombuffer(raw, np.uint8).astype(np.int64)
    if t.size == 0:
        return raw
    d = t.copy()
    d[1:] -= 128
    d = np.cumsum(d) & 0xFF
    d = d.astype(np.uint8)
    half = (d.size + 1) // 2
    out = np.empty_like(d)
    out[0::2] = d[:half]
    out[1::2] = d[half:]
    return out.tobytes()


def _decode(data, compression, expected):
    if len(data) == expected or compression == 0:
        return data
    if compression == 1:
        return _unpredict(_rle(data, expected))
    if compression in (2, 3):
        return _unpredict(zlib.decompress(data))
    raise ExrError(f"EXR compression {_NAMES.get(compression, compression)} is not supported")


def read(path):
    """Read an EXR file: a dict channel name -> float32 array (height x width), row 0 at the
    top, and the (width, height) of its data window."""
    with open(path, "rb") as f:
        buf = f.read()
    tiled, attrs, pos = _header(buf)
    chans = _channels(attrs["channels"][1])
    compression = attrs["compression"][1][0]
    xmin, ymin, xmax, ymax = struct.unpack("<iiii", attrs["dataWindow"][1])
    w, h = xmax - xmin + 1, ymax - ymin + 1
    planes = {name: np.zeros((h, w), _TYPES[t]) for name, t in chans}
    sizes = [_TYPES[t].itemsize for _n, t in chans]

    def fill(block, x0, y0, bw, bh):
        expected = bw * bh * sum(sizes)
        raw = _decode(block, compression, expected)
        if len(raw) != expected:
            raise ExrError("block of unexpected size")
        off = 0
        for row in range(bh):
            for (name, t), s in zip(chans, sizes):
                n = bw * s
                planes[name][y0 + row, x0:x0 + bw] = np.frombuffer(raw, _TYPES[t], bw, off)
                off += n

    if tiled:
        tx, ty, mode = struct.unpack("<IIB", attrs["tiles"][1])
        if mode & 0x0F != 0:
            raise ExrError("mip-mapped and rip-mapped EXR files are not supported")
        nx, ny = -(-w // tx), -(-h // ty)
        offsets = struct.unpack_from(f"<{nx * ny}Q", buf, pos)
        for o in offsets:
            cx, cy, _lx, _ly, size = struct.unpack_from("<iiiii", buf, o)
            x0, y0 = cx * tx, cy * ty
            fill(buf[o + 20:o + 20 + size], x0, y0, min(tx, w - x0), min(ty, h - y0))
    else:
        lines = _LINES.get(compression)
        if lines is None:
            raise ExrError(f"EXR compression {_NAMES.get(compression, compression)} is not supported")
        nblocks = -(-h // lines)
        offsets = struct.unpack_from(f"<{nblocks}Q", buf, pos)
        for o in offsets:
            y, size = struct.unpack_from("<ii", buf, o)
            y0 = y - ymin
            fill(buf[o + 8:o + 8 + size], 0, y0, w, min(lines, h - y0))
    return {k: v.astype(np.float32) for k, v in planes.items()}, (w, h)


def layers(path):
    """The RGB layers of an EXR: {'': beauty, 'NAME': layer, ...}, each height x width x 3
    float32, row 0 at the top. A layer is a prefix with .R, .G and .B channels."""
    planes, _size = read(path)
    out = {}
    for name in planes:
        prefix, _, last = name.rpartition(".")
        if last == "R" and all(f"{prefix + '.' if prefix else ''}{c}" in planes for c in "GB"):
            key = prefix + "." if prefix else ""
            out[prefix] = np.stack([planes[key + c] for c in "RGB"], axis=-1)
    return out
