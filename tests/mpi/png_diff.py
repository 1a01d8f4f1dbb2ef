#!/usr/bin/env python3
"""png_diff.py A.png B.png MAX: exit 0 when the two RGBA8 PNGs (as bccray writes them: 8-bit RGBA,
no interlace) have the same size and no channel differs by more than MAX; prints the largest
difference and how many channels differ."""
import struct
import sys
import zlib


def read(path):
    data = open(path, 'rb').read()
    if data[:8] != b'\x89PNG\r\n\x1a\n':
        sys.exit(f'{path}: not a PNG')
    pos, idat, w, h = 8, b'', 0, 0
    while pos < len(data):
        n, = struct.unpack('>I', data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b'IHDR':
            w, h, depth, colour = struct.unpack('>IIBB', body[:10])
            if depth != 8 or colour != 6:
                sys.exit(f'{path}: not 8-bit RGBA')
        elif kind == b'IDAT':
            idat += body
    raw, bpp = zlib.decompress(idat), 4
    stride, rows, prev, i = w * bpp, [], bytearray(w * bpp), 0
    for _ in range(h):
        f = raw[i]
        line = bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, rows


wa, ha, a = read(sys.argv[1])
wb, hb, b = read(sys.argv[2])
if (wa, ha) != (wb, hb):
    sys.exit(f'sizes differ: {wa}x{ha} and {wb}x{hb}')
worst = differing = 0
for ra, rb in zip(a, b):
    for x, y in zip(ra, rb):
        worst = max(worst, abs(x - y))
        differing += x != y
print(f'largest difference {worst}, {differing} channels differ')
sys.exit(0 if worst <= int(sys.argv[3]) else 1)
