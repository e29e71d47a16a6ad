"""An independent reader for a stripes recording: the Python `mcap` package, CRCs checked.

Usage: python3 tests/read_mcap.py FILE.mcap TRACERS SAMPLES
Exits non-zero with a message on the first thing that is wrong.
"""
import json
import sys

from mcap.reader import make_reader


def main(path, tracers, samples):
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        schemas = {s.name: s.encoding for s in summary.schemas.values()}
        assert schemas == {"stripes.TracerSamples": "jsonschema", "foxglove.SceneUpdate": "jsonschema"}, schemas
        topics = sorted(c.topic for c in summary.channels.values())
        assert topics == ["/paths", "/tracers/bulk", "/tracers/large", "/tracers/small"], topics
        assert summary.statistics.message_count == 1 + 3 * samples, summary.statistics.message_count
        last = 0
        count = 0
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert message.log_time >= last, "log times go back"
            last = message.log_time
            body = json.loads(message.data)
            count += 1
            if schema.name == "foxglove.SceneUpdate":
                assert len(body["entities"]) == 6
                for e in body["entities"]:
                    for line in e["lines"]:
                        assert line["type"] == 0 and line["points"]
            else:
                assert len(body["tracers"]) == tracers
                assert round(body["t"] * 1e9) == message.log_time
                for t in body["tracers"]:
                    assert 0.0 <= t["y"] <= 1.85 and 0.0 <= t["z"] <= 1.0
        assert count == 1 + 3 * samples
        meta = list(reader.iter_metadata())
        assert [m.name for m in meta] == ["stripes.wave"], meta
        atts = list(reader.iter_attachments())
        assert [a.name for a in atts] == ["scene.json"]
        json.loads(atts[0].data)
    print(f"read_mcap: {path} holds {count} messages as expected, CRCs valid")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
