"""The CSV writer process of long runs: ``python -m cosim.csv_writer PATH WIDTH INTEGER_COLUMNS``.

It reads blocks of rows from standard input (an 8-byte little-endian length, then that
many bytes of float64 values, row after row) and appends them to PATH as CSV lines, until
standard input closes. Integer columns (0-based, comma-separated) are written as integers.
"""

import array
import struct
import sys


def write_blocks(source, path: str, width: int, integer_columns: list):
    with open(path, "a") as file:
        while True:
            size = source.read(8)
            if len(size) < 8:
                break
            length = struct.unpack("<Q", size)[0]
            block = source.read(length)
            if len(block) < length:  # the run's process died mid-block: keep the complete rows
                block = block[:len(block) - len(block) % (8 * width)]
            values = array.array("d", block).tolist()
            lines = []
            for start in range(0, len(values) - width + 1, width):
                row = values[start:start + width]
                for column in integer_columns:
                    row[column] = int(row[column])
                lines.append(",".join(map(repr, row)))
            if lines:
                file.write("\n".join(lines) + "\n")
                file.flush()
            if len(block) < length:
                break


def main():
    path, width, integers = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    write_blocks(sys.stdin.buffer, path, width, [int(c) for c in integers.split(",") if c])


if __name__ == "__main__":
    main()
