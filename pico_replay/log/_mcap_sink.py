"""The child process of :class:`~pico_replay.log.mcap_writer.McapWriter`: compresses and writes.

Run as a script, ``python -P _mcap_sink.py FD COMPRESSION``, so that it imports only the standard
library, zstandard and lz4 (starting in about 40 ms) and shares no GIL with the recording. It
reads commands from stdin, each a ``<BQ`` kind and payload length and then the payload:

* ``RAW``: bytes to append to the file as they are (header, metadata, attachments, schema and
  channel records outside chunks);
* ``CHUNK``: ``<QQQ`` message start and end time and the length ``n`` of the uncompressed records,
  the ``n`` bytes of records, then the chunk's MessageIndex records. It is written as a Chunk
  record (MCAP spec, https://mcap.dev/spec: start, end, uncompressed size, CRC-32 of the records,
  compression, compressed records) followed by the message indexes, in one ``os.writev``.

Every command is written to the file descriptor ``FD`` (inherited, unbuffered) as soon as it has
been read whole, so what the parent handed over reaches the OS even if the parent is killed: at
end of input (the parent closed the pipe, or died) the sink stops, dropping only a command cut
short. It then reports on stdout, as u64s in command order, the file offset of each RAW and the
offset, record length and compressed size of each CHUNK, which the parent needs for the summary.
It ignores SIGINT and SIGTERM, so that Ctrl-C in a terminal (or a SIGTERM to the process group)
lets the parent finish the log; it still ends when the parent does, at the end of its input. An
error ends it with a traceback on stderr and exit status 1.
"""

from __future__ import annotations

import os
import signal
import struct
import sys
import zlib
from collections.abc import Callable, Sequence
from typing import BinaryIO, Final

RAW: Final = 1
CHUNK: Final = 2
COMMAND: Final = struct.Struct("<BQ")
CHUNK_HEAD: Final = struct.Struct("<QQQ")

_OP_CHUNK: Final = 0x06
_RECORD_HEAD: Final = struct.Struct("<BQQQQI")  # opcode, length, start, end, size, CRC
_U32: Final = struct.Struct("<I")
_U64: Final = struct.Struct("<Q")
_U64X3: Final = struct.Struct("<QQQ")

Buffer = bytes | bytearray | memoryview
#: Parts per ``os.writev`` call: IOV_MAX on Linux and macOS.
_IOV_MAX: Final = 1024


def write_all(fd: int, parts: Sequence[Buffer]) -> None:
    """Write ``parts`` to ``fd``, gathered (``os.writev``, up to ``IOV_MAX`` parts a call)."""
    for start in range(0, len(parts), _IOV_MAX):
        batch = parts[start : start + _IOV_MAX]
        total = sum(len(part) for part in batch)
        done = os.writev(fd, batch)
        if done < total:
            rest = memoryview(b"".join(batch))[done:]
            while rest:
                rest = rest[os.write(fd, rest) :]


#: Bytes after which the sink asks the kernel to start writing the file back to the disk.
_WRITEBACK_BYTES: Final = 4 << 20


def _start_writeback(fd: int, offset: int, length: int) -> None:
    """Start writing back ``length`` bytes from ``offset`` without waiting for them.

    ``POSIX_FADV_DONTNEED`` makes Linux queue the dirty pages for writeback and return (the pages
    stay cached until they are clean), so the fsync at the end of a long recording has only the
    last few megabytes left to wait for. Elsewhere this does nothing.
    """
    advise = getattr(os, "posix_fadvise", None)
    if advise is not None:
        advise(fd, offset, length, os.POSIX_FADV_DONTNEED)


def _compressor(compression: str) -> Callable[[memoryview], Buffer]:
    if compression == "zstd":
        import zstandard  # (only the compression in use is imported)

        # Level 1, not the default 3: on pico chunks (noisy float32 scans) it compresses to
        # 0.649 of the records against 0.645, in 0.7–0.85 of the time in our runs
        # (bench/log.py prints both).
        compress: Callable[[memoryview], bytes] = zstandard.ZstdCompressor(level=1).compress
        return compress
    if compression == "lz4":
        import lz4.frame  # type: ignore[import-untyped]

        return lz4.frame.compress  # type: ignore[no-any-return]
    if compression == "":
        return lambda records: records
    raise ValueError(f"unknown chunk compression {compression!r}")


def _read(stream: BinaryIO, size: int) -> bytes | None:
    data = stream.read(size)
    return data if len(data) == size else None


def run(fd: int, compression: str, commands: BinaryIO, report: BinaryIO) -> None:
    """Execute ``commands`` until their end, writing to ``fd``; then report the offsets."""
    compress = _compressor(compression)
    name = compression.encode()
    compression_field = _U32.pack(len(name)) + name
    position = os.lseek(fd, 0, os.SEEK_CUR)
    flushed = position  # written back to the disk, or on its way there
    offsets = bytearray()
    while (head := _read(commands, COMMAND.size)) is not None:
        kind, length = COMMAND.unpack(head)
        payload = _read(commands, length)
        if payload is None:
            break  # the parent died while sending this one
        if kind == RAW:
            write_all(fd, [payload])
            offsets += _U64.pack(position)
            position += length
        elif kind == CHUNK:
            start_ns, end_ns, size = CHUNK_HEAD.unpack_from(payload)
            view = memoryview(payload)
            records = view[CHUNK_HEAD.size : CHUNK_HEAD.size + size]
            indexes = view[CHUNK_HEAD.size + size :]
            data = compress(records)
            body_length = 8 + 8 + 8 + 4 + len(compression_field) + 8 + len(data)
            record_head = _RECORD_HEAD.pack(
                _OP_CHUNK, body_length, start_ns, end_ns, size, zlib.crc32(records)
            )
            record_head += compression_field + _U64.pack(len(data))
            write_all(fd, [record_head, data, indexes])
            chunk_length = len(record_head) + len(data)
            offsets += _U64X3.pack(position, chunk_length, len(data))
            position += chunk_length + len(indexes)
        else:
            raise ValueError(f"unknown command {kind}")
        if position - flushed >= _WRITEBACK_BYTES:
            _start_writeback(fd, flushed, position - flushed)
            flushed = position
    try:
        report.write(offsets)
        report.flush()
    except BrokenPipeError:
        pass  # the parent is gone; the file holds everything it sent


def main() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # (sent to a process group, as SIGINT is)
    run(int(sys.argv[1]), sys.argv[2], sys.stdin.buffer, sys.stdout.buffer)
    # Everything is written (unbuffered) and reported: skip the interpreter's teardown, which
    # the parent would otherwise wait for when it closes the log.
    os._exit(0)


if __name__ == "__main__":
    main()
