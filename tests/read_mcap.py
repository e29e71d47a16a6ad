"""An independent reader for a stripes recording: the Python `mcap` package with CRCs checked,
and every protobuf message decoded by the official `mcap-protobuf-support` decoder from the
descriptor sets in the file alone.

Usage: python3 tests/read_mcap.py FILE.mcap TRACERS SAMPLES WIDTH
Exits non-zero with a message on the first thing that is wrong.
"""
import json
import struct
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

SPECIES = ["bulk", "large", "small"]


def main(path, tracers, samples, width):
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        schemas = {s.name: s.encoding for s in summary.schemas.values()}
        assert schemas == {
            "foxglove.SceneUpdate": "protobuf",
            "foxglove.PointCloud": "protobuf",
            "tracersamples.TracerSamples": "protobuf",
            "linemeasures.LineMeasures": "protobuf",
        }, schemas
        topics = sorted(c.topic for c in summary.channels.values())
        want = sorted(
            ["/line/" + s for s in SPECIES]
            + ["/playback/" + s for s in SPECIES]
            + ["/scene"]
            + ["/tracers/" + s for s in SPECIES]
        )
        # The line's measures come at the surface's mesh times: every sample time of a
        # recording of at most 101 samples.
        assert samples <= 101, "this check counts the line messages of a small recording"
        assert topics == want, topics
        assert all(c.message_encoding == "protobuf" for c in summary.channels.values())
        assert summary.statistics.message_count == 3 + 9 * samples, summary.statistics.message_count
        count = 0
        lines = 0
        frames = {}
        scene_ids = []
        for schema, channel, message, proto in reader.iter_decoded_messages(log_time_order=True):
            count += 1
            if channel.topic == "/scene":
                assert message.log_time == 0
                assert len(proto.entities) == 3, [e.id for e in proto.entities]
                scene_ids += [e.id for e in proto.entities]
                for e in proto.entities:
                    if e.id.endswith("end-line"):
                        pts = e.lines[0].points
                        for a, b in zip(pts, pts[1:]):
                            gap = ((a.y - b.y) ** 2 + (a.z - b.z) ** 2) ** 0.5
                            assert gap <= 0.02 * width, f"{e.id}: gap {gap}"
                    elif e.id.endswith("surface"):
                        t = e.triangles[0]
                        assert len(t.points) >= 300 and len(t.colors) == len(t.points)
                        assert len(t.indices) % 3 == 0 and max(t.indices) < len(t.points)
                    else:
                        # The highlighted paths (five, or fewer distinct ones in a release of
                        # few tracers) and the release line.
                        assert 2 <= len(e.lines) <= 6 and all(l.type == 0 and l.points for l in e.lines)
            elif channel.topic.startswith("/playback/"):
                stamp = proto.timestamp.seconds * 10**9 + proto.timestamp.nanos
                assert stamp == message.log_time
                assert proto.point_stride == 16 and len(proto.data) % 16 == 0
                first = struct.unpack_from("<fff", proto.data, 0)
                frames.setdefault(channel.topic, []).append(first)
            elif channel.topic.startswith("/line/"):
                assert proto.species == channel.topic[len("/line/"):]
                assert round(proto.t * 1e9) == message.log_time
                assert proto.length_2d > 0 and proto.length_3d >= proto.length_2d
                # the release line crosses its probe, the middle of the line, once
                assert proto.t > 0 or proto.layers == 1
                assert proto.ballistic_limit > 0
                lines += 1
            else:
                assert len(proto.tracers) == tracers
                assert round(proto.t * 1e9) == message.log_time
                for t in proto.tracers:
                    assert 0.0 <= t.y <= width and 0.0 <= t.z <= 1.0
        assert count == 3 + 9 * samples
        assert lines == 3 * samples, lines
        want = sorted(f"paths/{s}{part}" for s in SPECIES for part in ["", "/end-line", "/surface"])
        assert sorted(scene_ids) == want, scene_ids
        for topic, pts in frames.items():
            assert len(pts) == samples, topic
            moved = sum(1 for a, b in zip(pts, pts[1:]) if a != b)
            assert moved >= samples - 2, f"{topic}: the playback does not move"
        meta = list(reader.iter_metadata())
        assert [m.name for m in meta] == ["stripes.wave"], meta
        atts = list(reader.iter_attachments())
        assert [a.name for a in atts] == ["scene.json"]
        json.loads(atts[0].data)
    print(f"read_mcap: {path} holds {count} messages as expected, CRCs valid, every protobuf message decoded")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]))
