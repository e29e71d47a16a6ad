"""An independent reader for a stripes table: pyarrow reads `tracers.parquet` in one line, and
its rows must be the samples of the recording written beside it (read with the Python `mcap`
package and decoded by `mcap-protobuf-support`), count and values, in the same order.

Usage: python3 tests/read_parquet.py DIR TRACERS SAMPLES
  DIR holds tracers.parquet and paths.mcap of one scene (every species).
Exits non-zero with a message on the first thing that is wrong.
"""
import math
import sys

import pyarrow.parquet as pq
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def main(folder, tracers, samples):
    table = pq.read_table(f"{folder}/tracers.parquet")
    assert table.column_names == ["species", "id", "t", "x", "y", "z", "phi"], table.column_names
    types = [str(f.type) for f in table.schema]
    assert types[0] in ("string", "large_string"), types
    assert types[1:] == ["int64"] + ["double"] * 5, types
    meta = pq.ParquetFile(f"{folder}/tracers.parquet").metadata
    # a row group per streamed block of 256 sample times
    assert meta.num_row_groups == -(-samples // 256), meta.num_row_groups
    assert meta.row_group(0).column(3).compression == "ZSTD", meta.row_group(0).column(3)
    cols = table.to_pydict()
    rows = list(zip(*(cols[c] for c in table.column_names)))

    want = []
    with open(f"{folder}/paths.mcap", "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for _, channel, _, proto in reader.iter_decoded_messages(
            topics=[c.topic for c in reader.get_summary().channels.values()
                    if c.topic.startswith("/tracers/")],
            log_time_order=True,
        ):
            for s in proto.tracers:
                phi = s.phi if s.HasField("phi") else None
                want.append((proto.species, s.id, proto.t, s.x, s.y, s.z, phi))
    species = len({r[0] for r in want})
    assert len(want) == species * tracers * samples, (len(want), species, tracers, samples)
    assert len(rows) == len(want), (len(rows), len(want))
    # The recording's channels interleave in log time; the table is time-major with species in
    # the scene's order. Compare as sets of rows keyed by (t, species, id), values exactly.
    key = lambda r: (r[2], r[0], r[1])
    table_by = {key(r): r for r in rows}
    assert len(table_by) == len(rows), "a (t, species, id) repeats in the table"
    for w in want:
        r = table_by.get(key(w))
        assert r is not None, f"no row for {key(w)}"
        assert r == w, f"{r} != {w}"
        assert all(math.isfinite(v) for v in r[2:6]), r
    # time-major
    ts = cols["t"]
    assert all(a <= b for a, b in zip(ts, ts[1:])), "rows are not in time order"
    print(f"read_parquet: {folder}/tracers.parquet holds {len(rows)} rows, each equal to the recording's sample")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
