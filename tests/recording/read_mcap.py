#!/usr/bin/env python3
"""Read a mocaman recording with Foxglove's own MCAP libraries (PyPI `mcap` and
`mcap-ros2-support`, the readers behind Foxglove's tooling) the way Foxglove opens a file: through
its summary section (statistics, channels, schemas, chunk and message indexes), then every message
decoded from its `ros2msg` schema and CDR encoding. Fails if a file has no summary or statistics,
a channel's encodings are not ROS 2's, a message does not decode, or the counts disagree with the
bag's metadata.yaml.

Usage: read_mcap.py BAG_DIR
"""
import re
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def main():
    bag = Path(sys.argv[1])
    files = sorted(bag.glob("*.mcap"))
    if not files:
        sys.exit(f"{bag}: no MCAP files")
    total = 0
    per_topic = {}
    for f in files:
        with open(f, "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                sys.exit(f"{f}: no summary section with statistics (Foxglove would have to scan the file)")
            for ch in summary.channels.values():
                schema = summary.schemas.get(ch.schema_id)
                if ch.message_encoding != "cdr" or schema is None or schema.encoding != "ros2msg":
                    sys.exit(f"{f}: channel {ch.topic}: encodings {ch.message_encoding}/{schema and schema.encoding}, want cdr/ros2msg")
            n = 0
            for _schema, channel, _message, decoded in reader.iter_decoded_messages():
                if decoded is None:
                    sys.exit(f"{f}: a message on {channel.topic} did not decode")
                n += 1
                per_topic[channel.topic] = per_topic.get(channel.topic, 0) + 1
            if n != summary.statistics.message_count:
                sys.exit(f"{f}: {n} messages read, the statistics say {summary.statistics.message_count}")
            total += n
    meta = (bag / "metadata.yaml").read_text()
    m = re.search(r"message_count:\s*(\d+)", meta)
    if m is None or int(m.group(1)) != total:
        sys.exit(f"{bag}: metadata.yaml says {m and m.group(1)} messages, the files hold {total}")
    print(f"mcap (Foxglove's readers): {bag}: {len(files)} files, {len(per_topic)} topics, {total} messages decoded")


if __name__ == "__main__":
    main()
