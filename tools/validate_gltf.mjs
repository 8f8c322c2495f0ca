// Validate a glTF 2.0 file (.glb or .gltf) with the Khronos glTF Validator and print its
// JSON report on stdout.
//
//   node tools/validate_gltf.mjs FILE
//
// External resources (a .gltf's .bin buffers, images) are read relative to FILE.
// Exit status: 0 when the report was printed (read numErrors from it), 2 when the file
// could not be read or the validator could not parse it at all.
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

const file = process.argv[2];
if (!file) {
  console.error("usage: node tools/validate_gltf.mjs FILE.glb|FILE.gltf");
  process.exit(2);
}

try {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    writeTimestamp: false,
    externalResourceFunction: async (uri) =>
      new Uint8Array(await readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)))),
  });
  process.stdout.write(JSON.stringify(report, null, 2) + "\n");
} catch (error) {
  console.error(`cannot validate ${file}: ${error}`);
  process.exit(2);
}
