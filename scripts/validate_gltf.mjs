// Runs the Khronos glTF validator on one .gltf/.glb file, prints its report, and exits non-zero
// when the report has any error or warning, so that CI and `tests/glb.rs` can gate on it.
//
// Usage: node scripts/validate_gltf.mjs FILE.glb
//
// The validator is an npm package this repository does not vendor: install it anywhere
// (`npm install --prefix DIR gltf-validator`) and name DIR in MACS_GLTF_VALIDATOR (the folder
// that holds node_modules/). Without it, Node's own resolution from this script is tried.
//
// Exit status: 0 valid (infos and hints allowed), 1 errors or warnings found, 2 could not
// validate. Warnings fail too: a valid file with warnings (an unnormalised quaternion, an
// accessor's wrong min/max) still plays wrongly in some engine.

import { readFile } from "node:fs/promises";
import { createRequire } from "node:module";
import path from "node:path";
import process from "node:process";

async function loadValidator() {
  const dir = process.env.MACS_GLTF_VALIDATOR;
  // createRequire resolves from a file inside the folder, as if a script there required it.
  const require = createRequire(
    dir ? path.join(path.resolve(dir), "noop.js") : import.meta.url,
  );
  return require("gltf-validator");
}

async function main() {
  const file = process.argv[2];
  if (!file || process.argv.length > 3) {
    console.error("usage: node scripts/validate_gltf.mjs FILE.glb");
    return 2;
  }
  let validator;
  try {
    validator = await loadValidator();
  } catch (error) {
    console.error(`cannot load gltf-validator (set MACS_GLTF_VALIDATOR): ${error.message}`);
    return 2;
  }
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0, // report everything
    writeTimestamp: false,
    // Buffers of a .gltf beside the file; a .glb needs none.
    externalResourceFunction: (uri) =>
      readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))).then(
        (data) => new Uint8Array(data),
      ),
  });
  console.log(JSON.stringify(report, null, 2));
  const { numErrors, numWarnings, numInfos, numHints } = report.issues;
  console.error(
    `${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints` +
      ` (glTF validator ${validator.version()})`,
  );
  return numErrors > 0 || numWarnings > 0 ? 1 : 0;
}

main().then(
  (code) => process.exit(code),
  (error) => {
    console.error(`validation failed: ${error?.stack ?? error}`);
    process.exit(2);
  },
);
