// Reads an MCAP file with the reference TypeScript library (@mcap/core) and prints a JSON
// summary on stdout: per channel the topic, encodings, schema and message count, from the
// indexed reader (summary, chunk indexes, message indexes) and from the streaming reader (every
// record in order, CRCs checked). Used by tests/integration/test_record.cpp.
//
//   node check_mcap.js FILE            indexed + streaming (a complete file)
//   node check_mcap.js --stream FILE   streaming only (a file without summary, e.g. a killed recorder)
"use strict";
const fs = require("fs");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const fzstd = require("fzstd");

const decompressHandlers = {
  zstd: (data, size) => fzstd.decompress(data, new Uint8Array(Number(size))),
};

async function indexed(path) {
  const handle = await fs.promises.open(path, "r");
  try {
    const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle), decompressHandlers });
    const counts = {};
    const order = [];
    let last = -1n;
    for await (const m of reader.readMessages()) {
      const topic = reader.channelsById.get(m.channelId).topic;
      counts[topic] = (counts[topic] || 0) + 1;
      if (m.logTime < last) order.push(`message out of log-time order on ${topic}`);
      last = m.logTime;
    }
    const channels = [];
    for (const [id, ch] of reader.channelsById) {
      const schema = reader.schemasById.get(ch.schemaId);
      channels.push({
        id,
        topic: ch.topic,
        messageEncoding: ch.messageEncoding,
        schemaName: schema ? schema.name : null,
        schemaEncoding: schema ? schema.encoding : null,
        schemaBytes: schema ? schema.data.length : 0,
        statisticsCount: reader.statistics ? Number(reader.statistics.channelMessageCounts.get(id) || 0n) : null,
        count: counts[ch.topic] || 0,
      });
    }
    const metadata = {};
    for await (const md of reader.readMetadata()) metadata[md.name] = Object.fromEntries(md.metadata);
    return {
      messageCount: reader.statistics ? Number(reader.statistics.messageCount) : null,
      chunkCount: reader.chunkIndexes.length,
      channels,
      metadata,
      orderErrors: order.length,
    };
  } finally {
    await handle.close();
  }
}

function stream(path) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(fs.readFileSync(path));
  const topics = new Map();
  const counts = {};
  let messages = 0;
  let chunks = 0;
  let error = null;
  try {
    for (let rec; (rec = reader.nextRecord()) !== undefined; ) {
      if (rec.type === "Channel") topics.set(rec.id, rec.topic);
      if (rec.type === "Message") {
        const t = topics.get(rec.channelId);
        counts[t] = (counts[t] || 0) + 1;
        ++messages;
      }
      if (rec.type === "MessageIndex") ++chunks;  // not exact: one per channel per chunk
    }
  } catch (e) {
    error = String(e && e.message ? e.message : e);
  }
  return { messages, counts, done: reader.done(), error, messageIndexRecords: chunks };
}

async function main() {
  const args = process.argv.slice(2);
  const streamOnly = args[0] === "--stream";
  const path = streamOnly ? args[1] : args[0];
  const out = { file: path, size: fs.statSync(path).size };
  if (!streamOnly) out.indexed = await indexed(path);
  out.stream = stream(path);
  process.stdout.write(JSON.stringify(out) + "\n");
}

main().catch((e) => {
  process.stdout.write(JSON.stringify({ error: String(e && e.stack ? e.stack : e) }) + "\n");
  process.exit(1);
});
