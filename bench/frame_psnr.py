#!/usr/bin/python3
"""PSNR (dB, peak 255) and the largest difference between the PNG frames of two tvvr output
directories, frame by frame; 'inf' where the pixels are identical. Decodes PNG itself (zlib and
numpy, 8-bit RGB or RGBA, no interlace), so it needs no imaging library.
usage: frame_psnr.py REFERENCE_DIR OTHER_DIR"""
import os
import struct
import sys
import zlib

import numpy as np


def read_png(path):
    data = open(path, 'rb').read()
    if data[:8] != b'\x89PNG\r\n\x1a\n':
        raise SystemExit(f'{path}: not a PNG')
    at, idat, w, h, ch = 8, b'', 0, 0, 0
    while at < len(data):
        n, kind = struct.unpack('>I4s', data[at:at + 8])
        body = data[at + 8:at + 8 + n]
        if kind == b'IHDR':
            w, h, depth, colour, _, _, interlace = struct.unpack('>IIBBBBB', body)
            if depth != 8 or colour not in (2, 6) or interlace:
                raise SystemExit(f'{path}: only 8-bit RGB/RGBA, not interlaced')
            ch = 3 if colour == 2 else 4
        elif kind == b'IDAT':
            idat += body
        at += 12 + n
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * ch)
    out = np.zeros((h, w * ch), dtype=np.int32)
    prev = np.zeros(w * ch, dtype=np.int32)
    for y in range(h):
        f, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        else:  # 1 (sub), 3 (average), 4 (Paeth): sequential along the row
            cur = np.zeros_like(line)
            for x in range(w * ch):
                a = cur[x - ch] if x >= ch else 0
                b = prev[x]
                c = prev[x - ch] if x >= ch else 0
                if f == 1:
                    p = a
                elif f == 3:
                    p = (a + b) // 2
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    p = a if pa <= pb and pa <= pc else b if pb <= pc else c
                cur[x] = (line[x] + p) & 255
        out[y] = cur
        prev = cur
    return out.reshape(h, w, ch)[:, :, :3]


def main():
    ref, other = sys.argv[1], sys.argv[2]
    names = sorted(n for n in os.listdir(ref) if n.startswith('frame_') and n.endswith('.png'))
    worst_db = float('inf')
    for n in names:
        a, b = read_png(os.path.join(ref, n)), read_png(os.path.join(other, n))
        mse = float(np.mean((a - b) ** 2))
        db = float('inf') if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)
        worst_db = min(worst_db, db)
        print(f'{n} psnr_db {db:.2f} max_abs {int(np.max(np.abs(a - b)))}')
    print(f'frames {len(names)} min_psnr_db {worst_db:.2f}')


main()
