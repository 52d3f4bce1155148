"""Reads the binary, zlib-compressed .vtu pieces impm writes (deal.II's
format: per array a base64 header of uint32 [blocks, block size, last block
size, compressed sizes...] followed by the base64 of the compressed blocks)
into numpy arrays, without VTK. Usage: fields = read_vtu(path);
fields['points'] is (n, 3), other names are the point or cell data arrays."""
import base64
import re
import struct
import zlib

import numpy

_TYPES = {"Float32": numpy.float32, "Float64": numpy.float64,
          "Int32": numpy.int32, "UInt8": numpy.uint8, "Int64": numpy.int64}


def _decode(text, dtype):
    text = text.strip()
    # The header: 4 bytes per entry; first decode the 3 leading entries.
    head = base64.b64decode(text[:8])
    n_blocks = struct.unpack("<I", head[:4])[0]
    header_len = 4 * (3 + n_blocks)
    header_b64 = 4 * ((header_len + 2) // 3)
    header = base64.b64decode(text[:header_b64])
    sizes = struct.unpack("<%dI" % (3 + n_blocks), header[:header_len])
    data = base64.b64decode(text[header_b64:])
    out, pos = [], 0
    for size in sizes[3:]:
        out.append(zlib.decompress(data[pos:pos + size]))
        pos += size
    return numpy.frombuffer(b"".join(out), dtype=dtype)


def read_vtu(path):
    with open(path) as f:
        content = f.read()
    fields = {}
    for match in re.finditer(r"<DataArray([^>]*)>(.*?)</DataArray>", content,
                             re.S):
        attributes, body = match.group(1), match.group(2)
        dtype = _TYPES[re.search(r'type="(\w+)"', attributes).group(1)]
        name = re.search(r'Name="([^"]*)"', attributes)
        components = re.search(r'NumberOfComponents="(\d+)"', attributes)
        values = _decode(body, dtype)
        if components is not None and int(components.group(1)) > 1:
            values = values.reshape(-1, int(components.group(1)))
        fields[name.group(1) if name else "points"] = values
    return fields
