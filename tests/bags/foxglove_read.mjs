// Read a rosbag2 MCAP with the npm readers Foxglove itself uses and decode every message.
//   NODE_PATH=<node_modules with @mcap/core @foxglove/rosmsg @foxglove/rosmsg2-serialization
//   @foxglove/wasm-zstd> node foxglove_read.mjs BAG.mcap
// Prints the profile, then the message count per topic as one JSON line.
import { McapIndexedReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import zstd from "@foxglove/wasm-zstd";
import { open } from "node:fs/promises";

const path = process.argv[2];
await zstd.isLoaded;
const fh = await open(path, "r");
const readable = {
  size: async () => BigInt((await fh.stat()).size),
  read: async (offset, length) => {
    const buf = new Uint8Array(Number(length));
    await fh.read(buf, 0, Number(length), Number(offset));
    return buf;
  },
};
const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: { zstd: (data, size) => zstd.decompress(data, Number(size)) },
});
console.log("profile", reader.header.profile);
const readers = new Map();
for (const [id, ch] of reader.channelsById) {
  const schema = reader.schemasById.get(ch.schemaId);
  const defs = parse(new TextDecoder().decode(schema.data), { ros2: true });
  readers.set(id, new MessageReader(defs));
}
const counts = {};
let sample = {};
for await (const msg of reader.readMessages()) {
  const ch = reader.channelsById.get(msg.channelId);
  const decoded = readers.get(msg.channelId).readMessage(msg.data);
  counts[ch.topic] = (counts[ch.topic] ?? 0) + 1;
  if (!sample[ch.topic]) sample[ch.topic] = decoded;
}
console.log(JSON.stringify(counts));
console.log("odom x", sample["/odom"]?.pose.pose.position.x);
