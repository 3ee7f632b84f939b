"""The end-of-allocation address in an HDF5 superblock, as a killed writer
leaves it, and its repair.

HDF5 flushes a file in an order of its own: the new chunks first, then the
metadata that points to them (in address order), and the superblock, which
holds the end-of-allocation address (EOA), last of all. A run killed inside a
flush can so leave a file whose index already points at chunks beyond the
EOA on disk. The bytes are there; HDF5 refuses to read them ("addr
overflow"), and a writer opening the file would truncate it to the EOA and
lose them. :func:`settle_end_of_allocation` moves the EOA to the end of the
file, which is what HDF5's own ``h5clear --increment`` does.

Superblocks of versions 2 and 3 (what drillstring writes) carry a Jenkins
lookup3 checksum, recomputed here; see the HDF5 File Format Specification,
"Superblock", and Bob Jenkins' lookup3.c (hashlittle) for the checksum.
"""

from __future__ import annotations

import os
import struct

__all__ = ["lookup3", "settle_end_of_allocation"]

_SIGNATURE = b"\x89HDF\r\n\x1a\n"
# Superblock versions 2 and 3: signature (8), version, size of offsets, size of
# lengths, flags (1 each), base, extension, end-of-file (= EOA) and root group
# addresses (8 each), checksum (4) over everything before it.
_EOA_AT = 28
_CHECKSUM_AT = 44
_MASK = 0xFFFFFFFF


def _rot(x: int, k: int) -> int:
    return ((x << k) | (x >> (32 - k))) & _MASK


def lookup3(data: bytes, initval: int = 0) -> int:
    """Bob Jenkins' lookup3 ``hashlittle`` of `data`: the checksum HDF5
    writes into its superblocks, object headers and index nodes."""
    n = len(data)
    a = b = c = (0xDEADBEEF + n + initval) & _MASK
    i = 0
    while n - i > 12:
        x, y, z = struct.unpack_from("<III", data, i)
        a, b, c = (a + x) & _MASK, (b + y) & _MASK, (c + z) & _MASK
        # mix(a, b, c): six rounds of one shape, the roles of a, b, c turning
        for r in (4, 6, 8, 16, 19, 4):
            a = ((a - c) & _MASK) ^ _rot(c, r)
            c = (c + b) & _MASK
            a, b, c = b, c, a
        i += 12
    if n == i:
        return c
    x, y, z = struct.unpack("<III", data[i:].ljust(12, b"\0"))
    a, b, c = (a + x) & _MASK, (b + y) & _MASK, (c + z) & _MASK
    # final(a, b, c)
    c = ((c ^ b) - _rot(b, 14)) & _MASK
    a = ((a ^ c) - _rot(c, 11)) & _MASK
    b = ((b ^ a) - _rot(a, 25)) & _MASK
    c = ((c ^ b) - _rot(b, 16)) & _MASK
    a = ((a ^ c) - _rot(c, 4)) & _MASK
    b = ((b ^ a) - _rot(a, 14)) & _MASK
    c = ((c ^ b) - _rot(b, 24)) & _MASK
    return c


def settle_end_of_allocation(path: str | os.PathLike[str]) -> bool:
    """Moves the EOA of the HDF5 file at `path` up to the file's size if a
    killed writer left it short (see the module docstring).

    Returns True if it did. Leaves alone a file whose EOA is already at or
    beyond its end, a file that is not HDF5 with a version 2 or 3 superblock
    at byte 0, a file it cannot open for writing (HDF5 reports all of those
    when it opens them) and a superblock whose checksum does not hold.
    Raises ValueError if another process holds the file (HDF5's lock: a run
    still writing it).
    """
    try:
        f = open(path, "r+b")
    except OSError:
        return False  # missing, a folder or read-only: opening it with HDF5 says what is wrong
    with f:
        _lock(f, path)
        head = bytearray(f.read(_CHECKSUM_AT + 4))
        if len(head) < _CHECKSUM_AT + 4 or head[:8] != _SIGNATURE or head[8] not in (2, 3) or head[9] != 8:
            return False
        if struct.unpack_from("<I", head, _CHECKSUM_AT)[0] != lookup3(bytes(head[:_CHECKSUM_AT])):
            return False
        eoa = struct.unpack_from("<Q", head, _EOA_AT)[0]
        size = os.fstat(f.fileno()).st_size
        if size <= eoa:
            return False
        struct.pack_into("<Q", head, _EOA_AT, size)
        struct.pack_into("<I", head, _CHECKSUM_AT, lookup3(bytes(head[:_CHECKSUM_AT])))
        f.seek(0)
        f.write(head)
        f.flush()
        os.fsync(f.fileno())
        return True


def _lock(f, path: str | os.PathLike[str]) -> None:
    """HDF5's own exclusive lock (flock), not waited for: a writer holds it."""
    try:
        import fcntl
    except ImportError:  # Windows: HDF5 locks differently; nothing to test against
        return
    try:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        raise ValueError(f"{os.fspath(path)}: the file is in use by another process "
                         "(a run still writing it?)") from None
